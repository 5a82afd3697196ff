"""Math backends with the semantics of spec §0.2, for scalars and for numpy arrays.

Every formula of the model is written once against a backend ``xp`` (STYLE §3.4):

* :data:`NP` works on numpy arrays (batch evaluation). It must be used inside
  ``np.errstate(all='ignore')``: IEEE results (0/0 = NaN, x/0 = ±Inf) propagate as in MATLAB.
* :data:`PY` works on plain Python floats (the node's 1-8 wheels, ~20x faster than numpy on
  tiny arrays). Python raises where numpy returns inf/nan, so ``div``, ``sqrt`` and ``acos``
  are guarded here to give the same IEEE results instead of raising.

Both expose the same names: ``sin cos tan atan atan2 exp log10 sqrt acos abs sgn sgnp div
where fmax fmin clip cos_atan``; ``atan2(y, x)`` is the four-quadrant arc tangent of y/x
(finite for any non-NaN input); ``cos_atan(x)`` is cos(atan(x)) computed as 1/sqrt(1 + x²), the
same value (to round-off) at a fraction of the cost of two transcendental calls.
``sgn(0) = 0`` and ``sgnp(0) = +1`` (spec §0.2 sgn and sgn⁺).  ``where(c, a, b)`` evaluates
both branches, so both must be safe.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np

_INF = math.inf
_NAN = math.nan


def _py_div(a: float, b: float) -> float:
    """IEEE division a/b for floats: x/0 = ±Inf, 0/0 = NaN (spec §0.2)."""
    if b != 0.0:
        return a / b
    if a != a or a == 0.0:  # NaN or 0
        return _NAN
    return math.copysign(_INF, a) * math.copysign(1.0, b)


def _py_sqrt(x: float) -> float:
    """Square root, NaN for negative input (as numpy)."""
    return math.sqrt(x) if x >= 0.0 else _NAN


def _py_acos(x: float) -> float:
    """Arc cosine, NaN outside [-1, 1] (as numpy)."""
    return math.acos(x) if -1.0 <= x <= 1.0 else _NAN


def _py_exp(x: float) -> float:
    """Exponential, +Inf on overflow (as numpy)."""
    try:
        return math.exp(x)
    except OverflowError:
        return _INF


def _py_sgn(x: float) -> float:
    """Sgn with sgn(0) = 0 (spec §0.2)."""
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


def _py_sgnp(x: float) -> float:
    """sgn⁺: as sgn but sgn⁺(0) = +1 (spec §0.2)."""
    return -1.0 if x < 0.0 else 1.0


def _py_where(c: bool, a: float, b: float) -> float:
    return a if c else b


def _py_fmax(a: float, b: float) -> float:
    """Maximum ignoring NaN (MATLAB max, numpy fmax)."""
    if a != a:
        return b
    if b != b:
        return a
    return a if a >= b else b


def _py_fmin(a: float, b: float) -> float:
    """Minimum ignoring NaN."""
    if a != a:
        return b
    if b != b:
        return a
    return a if a <= b else b


def _py_clip(x: float, lo: float, hi: float) -> float:
    """clamp(x, lo, hi) of spec §0.2; NaN passes through."""
    if x < lo:
        return lo
    if x > hi:
        return hi
    return x


def _py_cos_atan(x: float) -> float:
    """cos(atan(x)) = 1/sqrt(1 + x²); 0 for |x| beyond 1e154 (x² overflows to inf)."""
    return 1.0 / math.sqrt(1.0 + x * x)


def _py_log10(x: float) -> float:
    if x > 0.0:
        return math.log10(x)
    return -_INF if x == 0.0 else _NAN


def _np_sgnp(x):
    return np.where(x < 0.0, -1.0, 1.0)


def _np_cos_atan(x):
    """cos(atan(x)) = 1/sqrt(1 + x²) on arrays."""
    return 1.0 / np.sqrt(1.0 + x * x)


def _np_clip(x, lo, hi):
    """Clamp of spec §0.2: NaN passes through."""
    return np.where(x < lo, lo, np.where(x > hi, hi, x))


PY = SimpleNamespace(
    name='python',
    sin=math.sin, cos=math.cos, tan=math.tan, atan=math.atan, atan2=math.atan2, exp=_py_exp,
    log10=_py_log10, sqrt=_py_sqrt, acos=_py_acos, abs=abs, sgn=_py_sgn, sgnp=_py_sgnp,
    div=_py_div, where=_py_where, fmax=_py_fmax, fmin=_py_fmin, clip=_py_clip,
    cos_atan=_py_cos_atan, pi=math.pi,
)

NP = SimpleNamespace(
    name='numpy',
    sin=np.sin, cos=np.cos, tan=np.tan, atan=np.arctan, atan2=np.arctan2, exp=np.exp,
    log10=np.log10, sqrt=np.sqrt, acos=np.arccos, abs=np.abs, sgn=np.sign, sgnp=_np_sgnp,
    div=np.divide, where=np.where, fmax=np.fmax, fmin=np.fmin, clip=_np_clip,
    cos_atan=_np_cos_atan, pi=math.pi,
)
