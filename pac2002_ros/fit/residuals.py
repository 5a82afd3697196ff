"""Residuals of one stage: the model (`steady_state.evaluate`) minus the measurements.

There is no formula here: candidate coefficients are put into a `TireParams` with
`dataclasses.replace` and the one vectorised evaluator is called on all rows of the stage.
Each channel's residual is divided by that channel's scale (its peak |value| in the stage
rows), so channels of different units weigh alike; non-finite model values become a large
finite penalty so that the optimiser backs off.
"""

from collections.abc import Callable
import dataclasses
import math
import time
from typing import Any

import numpy as np
import numpy.typing as npt

from pac2002_ros.errors import ModelInputError, ParamError
from pac2002_ros.fit.data import Measurements

Array = npt.NDArray[np.float64]

FIT_MODE = 111            # limits on: E <= 1 clamps as in use; inputs never saturate because
                          # the fitting copy of the template has ranges enclosing the data
PENALTY = 1e2             # scaled residual that replaces a non-finite model value
RANGES = (('FZMIN', 'FZMAX', 'Fz'), ('KPUMIN', 'KPUMAX', 'kappa'),
          ('ALPMIN', 'ALPMAX', 'alpha'), ('CAMMIN', 'CAMMAX', 'gamma'))


def channel_scale(values: Array) -> float:
    """Residual scale of a channel: peak |value| of its finite entries (1 when all zero)."""
    v = values[np.isfinite(values)]
    peak = float(np.max(np.abs(v))) if v.size else 0.0
    return peak if peak > 0.0 else 1.0


def widen_ranges(params: Any, data: Any) -> tuple[Any, list[str]]:
    """Widen the validity ranges of `params` to enclose the data.

    Parameters
    ----------
    params : TireParams
        Parameters to widen.
    data : Measurements or any object with Fz, kappa, alpha, gamma arrays
        The inputs to enclose.

    Returns
    -------
    TireParams
        The widened parameters.
    list of str
        One message per changed range value.
    """
    new, msgs = {}, []
    for lo, hi, col in RANGES:
        v = getattr(data, col)
        vmin, vmax = float(v.min()), float(v.max())
        if vmin < getattr(params, lo):
            new[lo] = vmin
        if vmax > getattr(params, hi):
            new[hi] = vmax
    for k, v in new.items():
        msgs.append(f'range {k} widened from {getattr(params, k):.6g} to {v:.6g} to cover '
                    'the data')
    return (dataclasses.replace(params, **new) if new else params), msgs


class Residuals:
    """Callable ``x -> r`` for `scipy.optimize.least_squares` over the coefficients `names`.

    It also keeps the best point seen (`best_x`, `best_cost`) so that an interrupted fit can
    keep it, and reports progress through `progress(evals, cost, best_cost)`.

    Parameters
    ----------
    base : TireParams
        Parameters of every coefficient that is not varied.
    names : sequence of str
        Varied coefficients (verbatim .tir names).
    data : Measurements
        The stage rows.
    channels : sequence of str
        Channels in the residual (those absent from `data` are skipped).
    mode : int, optional
        Evaluation mode (default `FIT_MODE`).
    progress : callable or None, optional
        Called as ``progress(evals, cost, best_cost)`` about every `every_s` seconds.
    every_s : float, optional
        Progress period [s].
    """

    def __init__(self, base: Any, names: list[str] | tuple[str, ...], data: Measurements,
                 channels: list[str] | tuple[str, ...], mode: int = FIT_MODE,
                 progress: Callable[[int, float, float], None] | None = None,
                 every_s: float = 1.0) -> None:
        self.base = base
        self.names = tuple(names)
        self.data = data
        self.mode = mode
        self.channels = tuple(c for c in channels if c in data.channels)
        self.rows = {c: np.flatnonzero(np.isfinite(data.channels[c])) for c in self.channels}
        self.meas = {c: data.channels[c][self.rows[c]] for c in self.channels}
        self.scale = {c: channel_scale(self.meas[c]) for c in self.channels}
        self.size = sum(r.size for r in self.rows.values())
        self.evals = 0
        self.best_cost = math.inf
        self.best_x: Array | None = None
        self.progress = progress
        self.every_s = every_s
        self._last = time.monotonic()

    def params(self, x: Array) -> Any:
        """TireParams with the coefficients `names` set to `x`."""
        return dataclasses.replace(self.base, **dict(zip(self.names, map(float, x),
                                                         strict=True)))

    def outputs(self, params: Any) -> Any:
        """Model outputs (steady_state.Outputs) at the rows of the data."""
        from pac2002_ros.model.steady_state import evaluate

        d = self.data
        with np.errstate(all='ignore'):
            return evaluate(params, d.Fz, d.kappa, d.alpha, d.gamma, 0.0, d.Vx, mode=self.mode)

    def residual_of(self, params: Any) -> Array:
        """Scaled residual vector (model - measurement) / scale for `params`."""
        try:
            out = self.outputs(params)
        except (ParamError, ModelInputError, FloatingPointError, ZeroDivisionError):
            return np.full(self.size, PENALTY)
        parts = []
        for c in self.channels:
            model = np.asarray(getattr(out, c), dtype=float)[self.rows[c]]
            r = (model - self.meas[c]) / self.scale[c]
            parts.append(np.where(np.isfinite(r), r, PENALTY))
        return np.concatenate(parts) if parts else np.zeros(0)

    def __call__(self, x: Array) -> Array:
        """Scaled residual vector at coefficient values `x`; records the best point."""
        try:
            p = self.params(x)
        except (ParamError, TypeError, ValueError):
            return np.full(self.size, PENALTY)
        r = self.residual_of(p)
        cost = 0.5 * float(r @ r)
        self.evals += 1
        if cost < self.best_cost:
            self.best_cost, self.best_x = cost, np.array(x, dtype=float)
        if self.progress is not None and time.monotonic() - self._last >= self.every_s:
            self._last = time.monotonic()
            self.progress(self.evals, cost, self.best_cost)
        return r

    def rms(self, params: Any) -> dict[str, float]:
        """RMS error per channel [N or N m] at `params` (unscaled)."""
        r = self.residual_of(params)
        out, i = {}, 0
        for c in self.channels:
            n = self.rows[c].size
            out[c] = float(np.sqrt(np.mean(r[i:i + n] ** 2)) * self.scale[c]) if n else 0.0
            i += n
        return out
