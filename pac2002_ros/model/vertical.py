"""Vertical load from tyre deflection: Fz(rho, rho_dot) (seed §3.1 items 3-5, spec §4 #17).

A simulator can send the load itself or the tyre deflection rho = R0 - Rl [m] (E1) and its rate
[m/s] (> 0 compressing).  :class:`VerticalModel` turns them into Fz >= 0:

``Fz = max(F_el(rho) + VERTICAL_DAMPING·rho_dot + F_bottom(rho), 0)``

* elastic part ``F_el``, first match wins:

  1. a ``[DEFLECTION_LOAD_CURVE]`` table: monotone cubic (Fritsch-Carlson) interpolation,
     linear extrapolation with the end slopes (the Adams spline, spec §4 #17) [A] [R];
  2. preset ``pac2002``: the Adams law
     ``(QFZ1·x + QFZ2·x² + QFZ3·γ²·x)·(1 + QPFZ1·dpi)·LCZ·FNOMIN``, x = rho/R0, with
     QFZ1 = VERTICAL_STIFFNESS·R0/FNOMIN when the file has no (or a zero) QFZ1 [C] (§4 #17);
  3. preset ``mfeval``: MF 6.1's law that MFeval inverts for Rl (E115-E117):
     ``(Q_FZ2·x² + Q_FZ1·x)·E``, Q_FZ1 from VERTICAL_STIFFNESS (E115), E of E116 with the
     omega, Fx and Fy terms;
* rim contact ``F_bottom``: the ``[BOTTOMING_CURVE]`` table (its first column is the tyre
  deflection, as in the Goodyear G275 file) by the same interpolation, 0 below its first row;
  without a table, ``BOTTOM_STIFF·max(rho - (R0 - RIM_RADIUS - BOTTOM_OFFST), 0)`` (the MF 6.1
  bottoming law, BOTTOM_* defaults of spec §2.6) [R] (pinned by test_bottoming_law_without_table).

One source on floats: :func:`vertical_load` (with :func:`elastic_load`, :func:`bottom_load`,
:func:`curve_value`) is written in the step-function subset of ``transient/compiled.py``, which
copies it into the compiled step modules (``loads``: every wheel's Fz in one call, issue 9);
:class:`VerticalModel` runs the same functions on floats, and element by element on arrays.
numpy only (no scipy).

[R] pinned by test_load_table_is_interpolated_monotonically.
"""

from __future__ import annotations

import itertools
from typing import NamedTuple

import numpy as np

from pac2002_ros.errors import ModelInputError
from pac2002_ros.model import backend
from pac2002_ros.model.common import pressure_increment
from pac2002_ros.model.extras import q_fz1, speed_force_factor
from pac2002_ros.model.modes import PRESETS


class MonotoneCubic:
    """Monotone piecewise-cubic Hermite interpolant (Fritsch & Carlson 1980), numpy only.

    Parameters
    ----------
    x : sequence of float
        Strictly increasing abscissae (at least 2).
    y : sequence of float
        Ordinates.

    Notes
    -----
    Slopes: harmonic mean of the neighbouring secants where they have the same sign, else 0
    (Fritsch-Butland form, also used by scipy's PchipInterpolator); one-sided three-point ends
    limited to keep monotonicity.  Outside [x0, xn] the curve continues linearly with the end
    slopes (``extrapolate='linear'``) or stays at the end values (``'constant'``).
    """

    def __init__(self, x, y, extrapolate: str = 'linear') -> None:
        xs = [float(v) for v in x]
        ys = [float(v) for v in y]
        if len(xs) < 2 or len(xs) != len(ys):
            raise ModelInputError(f'monotone curve needs >= 2 (x, y) pairs, got {len(xs)}')
        if any(b <= a for a, b in itertools.pairwise(xs)):
            raise ModelInputError(f'curve abscissae must increase strictly: {xs}')
        if extrapolate not in ('linear', 'constant'):
            raise ModelInputError(f'extrapolate must be linear or constant, got {extrapolate!r}')
        h = [b - a for a, b in itertools.pairwise(xs)]
        d = [(ys[i + 1] - ys[i]) / h[i] for i in range(len(h))]
        n = len(xs)
        m = [0.0] * n
        if n == 2:
            m = [d[0], d[0]]
        else:
            for k in range(1, n - 1):
                if d[k - 1] * d[k] > 0.0:
                    w1, w2 = 2.0 * h[k] + h[k - 1], h[k] + 2.0 * h[k - 1]
                    m[k] = (w1 + w2) / (w1 / d[k - 1] + w2 / d[k])
            m[0] = _end_slope(h[0], h[1], d[0], d[1])
            m[-1] = _end_slope(h[-1], h[-2], d[-1], d[-2])
        self.x, self.y, self.m = xs, ys, m
        self.linear = extrapolate == 'linear'

    def __call__(self, q):
        """Evaluate at ``q`` (float or array)."""
        xs, ys, m, n = self.x, self.y, self.m, float(len(self.x))
        lin = 1.0 if self.linear else 0.0
        return _each(lambda v: curve_value(xs, ys, m, n, lin, v), q)


def _end_slope(h0: float, h1: float, d0: float, d1: float) -> float:
    """Three-point end slope, limited to keep the interpolant monotone (Fritsch-Carlson)."""
    s = ((2.0 * h0 + h1) * d0 - h0 * d1) / (h0 + h1)
    if s * d0 <= 0.0:
        return 0.0
    if d0 * d1 <= 0.0 and abs(s) > abs(3.0 * d0):
        return 3.0 * d0
    return s


def _hermite(t, h, y0, y1, m0, m1):
    """Cubic Hermite segment at the local coordinate t in [0, 1]."""
    t2 = t * t
    t3 = t2 * t
    return ((2.0 * t3 - 3.0 * t2 + 1.0) * y0 + (t3 - 2.0 * t2 + t) * h * m0
            + (-2.0 * t3 + 3.0 * t2) * y1 + (t3 - t2) * h * m1)


class VerticalConst(NamedTuple):
    """Per-tyre constants of :func:`vertical_load` (floats: a compiled step's row)."""

    law: float          # LAW_PAC2002, LAW_MFEVAL or LAW_TABLE (the elastic part)
    q1: float           # QFZ1 (pac2002) or Q_FZ1 (mfeval, E115)
    q2: float           # QFZ2 or Q_FZ2
    q3: float           # QFZ3 (pac2002 camber term)
    scale: float        # pressure, LCZ and FNOMIN factor [N]
    R0: float           # UNLOADED_RADIUS [m]
    damping: float      # VERTICAL_DAMPING [N s/m]
    n_load: float       # points of the [DEFLECTION_LOAD_CURVE] table (0: none)
    n_bottom: float     # points of the [BOTTOMING_CURVE] table (0: none)
    stiff: float        # BOTTOM_STIFF [N/m] (no bottoming table)
    rho_bottom: float   # deflection where the rim meets the road [m] [R]


LAW_PAC2002, LAW_MFEVAL, LAW_TABLE = 0.0, 1.0, 2.0


def curve_value(xs, ys, ms, n: float, linear: float, q: float) -> float:
    """Monotone cubic through the first ``n`` points (xs, ys) with slopes ms, at ``q``.

    Beyond the ends: linear with the end slopes (``linear`` > 0) or the end values.  The one
    evaluation of :class:`MonotoneCubic` (and of the compiled vertical load).
    """
    last = int(n) - 1
    if q <= xs[0]:
        return ys[0] + (ms[0] * (q - xs[0]) if linear > 0.0 else 0.0)
    if q >= xs[last]:
        return ys[last] + (ms[last] * (q - xs[last]) if linear > 0.0 else 0.0)
    k = 0
    for j in range(1, last):             # the segment xs[k] <= q < xs[k + 1] (short tables)
        if xs[j] <= q:
            k = j
        else:
            break
    h = xs[k + 1] - xs[k]
    return _hermite((q - xs[k]) / h, h, ys[k], ys[k + 1], ms[k], ms[k + 1])


def elastic_load(P, V: VerticalConst, T, rho: float, gamma: float, omega: float, Fx: float,
                 Fy: float) -> float:
    """Elastic load F_el(rho) [N] of one tyre (module docstring); < 0 possible for rho < 0.

    ``T``: the tables, ``T[0]`` = (x, y, slopes) of [DEFLECTION_LOAD_CURVE], ``T[1]`` of
    [BOTTOMING_CURVE].
    """
    if V.law == LAW_TABLE:
        L = T[0]
        return curve_value(L[0], L[1], L[2], V.n_load, 1.0, rho)        # §4 #17 table [A]
    x = rho / V.R0
    if V.law == LAW_PAC2002:
        return (V.q1 * x + V.q2 * x * x + V.q3 * gamma * gamma * x) * V.scale   # §4 #17 [C]
    E = speed_force_factor(backend.PY, P, omega, Fx, Fy)                # E116 [B A3.3]
    return (V.q2 * x * x + V.q1 * x) * E * V.scale                      # E117 (Fz of x)


def bottom_load(V: VerticalConst, T, rho: float) -> float:
    """Rim-contact load [N] (>= 0): [BOTTOMING_CURVE] (0 below its first row) or the law [R].

    The law without a table: BOTTOM_STIFF·max(rho - rho_bottom, 0) [R] (pinned by
    test_bottoming_law_without_table).
    """
    if V.n_bottom > 0.0:
        B = T[1]
        if rho < B[0][0]:
            return 0.0
        return max(curve_value(B[0], B[1], B[2], V.n_bottom, 1.0, rho), 0.0)
    return V.stiff * max(rho - V.rho_bottom, 0.0)


def vertical_load(P, V: VerticalConst, T, rho: float, rho_dot: float, gamma: float,
                  omega: float, Fx: float, Fy: float) -> float:
    """Vertical load Fz >= 0 [N] of one tyre at deflection ``rho`` (module docstring).

    The one source of the vertical law: :class:`VerticalModel` runs it on floats, a compiled
    step module (``transient/compiled.py``) copies it.  0 when ``rho`` <= 0 (off the road),
    when the sum is negative (the road only pushes) or not finite.
    """
    if not rho > 0.0:
        return 0.0                                                      # no contact, no load
    Fz = (elastic_load(P, V, T, rho, gamma, omega, Fx, Fy) + V.damping * rho_dot
          + bottom_load(V, T, rho))
    if Fz > 0.0 and Fz - Fz == 0.0:
        return Fz
    return 0.0


class VerticalModel:
    """Vertical tyre force from deflection and deflection rate for one tyre.

    Parameters
    ----------
    params : TireParams
        Tyre parameters (SI).
    preset : str
        ``'mfeval'`` or ``'pac2002'``: which elastic law applies without a load table.

    Attributes
    ----------
    const : VerticalConst
        The constants of :func:`vertical_load`.
    tables : tuple
        ``(x, y, slopes)`` of the load and the bottoming curve (empty lists: no table).
    """

    def __init__(self, params, preset: str = 'mfeval') -> None:
        if preset not in PRESETS:
            raise ModelInputError(f'preset must be one of {PRESETS}, got {preset!r}')
        P = params
        self.params, self.preset = P, preset
        table = tuple(getattr(P, 'DEFLECTION_LOAD_CURVE', ()) or ())
        self.load_curve = _curve(table, 'DEFLECTION_LOAD_CURVE', P) if table else None
        bottom = tuple(getattr(P, 'BOTTOMING_CURVE', ()) or ())
        self.bottom_curve = _curve(bottom, 'BOTTOMING_CURVE', P) if bottom else None
        dpi = pressure_increment(backend.PY, P, P.INFLPRES)             # E14 [B 4.E2b]
        k = P.VERTICAL_STIFFNESS * P.UNLOADED_RADIUS / P.FNOMIN
        if preset == 'pac2002':
            qfz1 = P.QFZ1 if (P.QFZ1 != 0.0 and 'QFZ1' not in P.defaults_used) else k  # §4 #17 [C]
            q1, q2, q3 = qfz1, P.QFZ2, P.QFZ3
            scale = (1.0 + P.QPFZ1 * dpi) * P.LCZ * P.FNOMIN            # §4 #17 [C]
            law = LAW_PAC2002
        else:
            q1, q2, q3 = q_fz1(P), P.Q_FZ2, 0.0                         # E115 [P eq 4]
            scale = (1.0 + P.PFZ1 * dpi) * P.FNOMIN                     # E116 factor [B A3.3]
            law = LAW_MFEVAL
        if self.load_curve is not None:
            law = LAW_TABLE
        curves = (self.load_curve, self.bottom_curve)
        self.tables = tuple((c.x, c.y, c.m) if c else ([], [], []) for c in curves)
        self.const = VerticalConst(
            law, q1, q2, q3, scale, P.UNLOADED_RADIUS, P.VERTICAL_DAMPING,
            float(len(self.tables[0][0])), float(len(self.tables[1][0])), P.BOTTOM_STIFF,
            P.UNLOADED_RADIUS - P.RIM_RADIUS - P.BOTTOM_OFFST)          # [R] MF 6.1 law

    def elastic(self, rho, gamma=0.0, omega=0.0, Fx=0.0, Fy=0.0):
        """Elastic load F_el(rho) [N] (no damping, no bottoming); may be < 0 for rho < 0."""
        P, V, T = self.params, self.const, self.tables
        return _each(lambda r, g, o, x, y: elastic_load(P, V, T, r, g, o, x, y),
                     rho, gamma, omega, Fx, Fy)

    def bottoming(self, rho):
        """Rim-contact load [N] (>= 0): [BOTTOMING_CURVE] or the BOTTOM_STIFF law [R].

        [R] pinned by test_bottoming_law_without_table.
        """
        V, T = self.const, self.tables
        return _each(lambda r: bottom_load(V, T, r), rho)

    def force(self, rho, rho_dot=0.0, gamma=0.0, omega=0.0, Fx=0.0, Fy=0.0):
        """Vertical load Fz >= 0 [N] (:func:`vertical_load`).

        Parameters
        ----------
        rho : float or array
            Tyre deflection R0 - Rl [m] (E1); <= 0 means not in contact.
        rho_dot : float or array
            Deflection rate [m/s] (> 0 compressing).
        gamma : float or array
            Inclination angle [rad] (pac2002 QFZ3 term).
        omega : float or array
            Spin rate [rad/s] (mfeval Q_V2 term, E116).
        Fx, Fy : float or array
            Horizontal forces [N] (mfeval Q_FCX, Q_FCY terms, E116).

        Returns
        -------
        float or ndarray
            Fz [N], finite and >= 0; 0 whenever rho <= 0 (tyre off the road).
        """
        P, V, T = self.params, self.const, self.tables
        if (type(rho) in _SCALARS and type(rho_dot) in _SCALARS and type(gamma) in _SCALARS
                and type(omega) in _SCALARS and type(Fx) in _SCALARS
                and type(Fy) in _SCALARS):          # the per-step path: plain floats
            return vertical_load(P, V, T, rho, rho_dot, gamma, omega, Fx, Fy)
        return _each(lambda *a: vertical_load(P, V, T, *a), rho, rho_dot, gamma, omega, Fx, Fy)


def vertical_force(params, rho, rho_dot=0.0, gamma=0.0, omega=0.0, preset: str = 'mfeval'):
    """Fz [N] from deflection ``rho`` [m] and rate ``rho_dot`` [m/s]; see :class:`VerticalModel`.

    Parameters
    ----------
    params : TireParams
        Tyre parameters.
    rho : float or array
        Deflection R0 - Rl [m].
    rho_dot : float or array
        Deflection rate [m/s].
    gamma : float or array
        Inclination angle [rad].
    omega : float or array
        Spin rate [rad/s].
    preset : str
        ``'mfeval'`` or ``'pac2002'``.

    Returns
    -------
    float or ndarray
        Fz >= 0 [N].
    """
    return VerticalModel(params, preset).force(rho, rho_dot, gamma, omega)


def _curve(table, name: str, P) -> MonotoneCubic:
    pts = sorted((float(a), float(b)) for a, b in table)
    try:
        return MonotoneCubic([a for a, _ in pts], [b for _, b in pts])
    except ModelInputError as err:
        src = getattr(P, 'source', '') or '<params>'
        raise ModelInputError(f'{src}: [{name}]: {err}') from None


_SCALARS = (float, int)


def _each(fn, *args):
    """``fn`` of floats at every element of the broadcast ``args``.

    A float if all are scalars, else a float array: the array path of the float law.
    """
    if all(type(a) in _SCALARS or np.ndim(a) == 0 for a in args):
        return float(fn(*(float(a) for a in args)))
    b = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in args))
    out = np.empty(b[0].shape)
    flat = out.reshape(-1)
    for k, vals in enumerate(zip(*(x.ravel().tolist() for x in b), strict=True)):
        flat[k] = fn(*vals)
    return out
