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

numpy only (no scipy): floats in give floats out, arrays give arrays; the formulas go through
the math backend (``backend.PY`` for floats, ``backend.NP`` when any input is an array).

[R] pinned by test_load_table_is_interpolated_monotonically.
"""

from __future__ import annotations

from bisect import bisect_right
import itertools
import math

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
        self._xa, self._ya, self._ma = np.array(xs), np.array(ys), np.array(m)

    def __call__(self, q):
        """Evaluate at ``q`` (float or array)."""
        if np.ndim(q) == 0:
            return self._scalar(float(q))
        return self._array(np.asarray(q, dtype=float))

    def _scalar(self, q: float) -> float:
        xs, ys, m = self.x, self.y, self.m
        if q <= xs[0]:
            return ys[0] + (m[0] * (q - xs[0]) if self.linear else 0.0)
        if q >= xs[-1]:
            return ys[-1] + (m[-1] * (q - xs[-1]) if self.linear else 0.0)
        k = bisect_right(xs, q) - 1
        h = xs[k + 1] - xs[k]
        t = (q - xs[k]) / h
        return _hermite(t, h, ys[k], ys[k + 1], m[k], m[k + 1])

    def _array(self, q):
        xs, ys, m = self._xa, self._ya, self._ma
        k = np.clip(np.searchsorted(xs, q, side='right') - 1, 0, len(xs) - 2)
        h = xs[k + 1] - xs[k]
        t = np.clip((q - xs[k]) / h, 0.0, 1.0)
        out = _hermite(t, h, ys[k], ys[k + 1], m[k], m[k + 1])
        lo_slope = m[0] if self.linear else 0.0
        hi_slope = m[-1] if self.linear else 0.0
        out = np.where(q < xs[0], ys[0] + lo_slope * (q - xs[0]), out)
        return np.where(q > xs[-1], ys[-1] + hi_slope * (q - xs[-1]), out)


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


class VerticalModel:
    """Vertical tyre force from deflection and deflection rate for one tyre.

    Parameters
    ----------
    params : TireParams
        Tyre parameters (SI).
    preset : str
        ``'mfeval'`` or ``'pac2002'``: which elastic law applies without a load table.
    """

    def __init__(self, params, preset: str = 'mfeval') -> None:
        if preset not in PRESETS:
            raise ModelInputError(f'preset must be one of {PRESETS}, got {preset!r}')
        P = params
        self.params, self.preset = P, preset
        self.R0, self.FNOMIN = P.UNLOADED_RADIUS, P.FNOMIN
        self.damping = P.VERTICAL_DAMPING
        table = tuple(getattr(P, 'DEFLECTION_LOAD_CURVE', ()) or ())
        self.load_curve = _curve(table, 'DEFLECTION_LOAD_CURVE', P) if table else None
        bottom = tuple(getattr(P, 'BOTTOMING_CURVE', ()) or ())
        self.bottom_curve = _curve(bottom, 'BOTTOMING_CURVE', P) if bottom else None
        # [R] below: pinned by test_bottoming_law_without_table
        self.rho_bottom = P.UNLOADED_RADIUS - P.RIM_RADIUS - P.BOTTOM_OFFST  # [R] MF 6.1 law
        dpi = pressure_increment(backend.PY, P, P.INFLPRES)             # E14 [B 4.E2b]
        self.dpi = dpi
        k = P.VERTICAL_STIFFNESS * P.UNLOADED_RADIUS / P.FNOMIN
        if preset == 'pac2002':
            qfz1 = P.QFZ1 if (P.QFZ1 != 0.0 and 'QFZ1' not in P.defaults_used) else k  # §4 #17 [C]
            self.q1, self.q2 = qfz1, P.QFZ2
            self.scale = (1.0 + P.QPFZ1 * dpi) * P.LCZ * P.FNOMIN        # §4 #17 [C]
        else:
            self.q1 = q_fz1(P)                                          # E115 [P eq 4]
            self.q2 = P.Q_FZ2
            self.scale = (1.0 + P.PFZ1 * dpi) * P.FNOMIN                # E116 factor [B A3.3]

    def elastic(self, rho, gamma=0.0, omega=0.0, Fx=0.0, Fy=0.0):
        """Elastic load F_el(rho) [N] (no damping, no bottoming); may be < 0 for rho < 0."""
        if self.load_curve is not None:
            return self.load_curve(rho)                                 # §4 #17 table [A]
        x = rho / self.R0
        if self.preset == 'pac2002':
            g2 = gamma * gamma
            return (self.q1 * x + self.q2 * x * x + self.params.QFZ3 * g2 * x) * self.scale
        E = speed_force_factor(_xp(omega, Fx, Fy), self.params, omega, Fx, Fy)  # E116
        return (self.q2 * x * x + self.q1 * x) * E * self.scale         # E117 (Fz of x)

    def bottoming(self, rho):
        """Rim-contact load [N] (>= 0): [BOTTOMING_CURVE] or the BOTTOM_STIFF law [R].

        [R] pinned by test_bottoming_law_without_table.
        """
        xp = _xp(rho)
        if self.bottom_curve is not None:
            f = self.bottom_curve(rho)
            first = self.bottom_curve.x[0]
            return xp.where(rho < first, 0.0, xp.fmax(f, 0.0))
        return self.params.BOTTOM_STIFF * xp.fmax(rho - self.rho_bottom, 0.0)

    def force(self, rho, rho_dot=0.0, gamma=0.0, omega=0.0, Fx=0.0, Fy=0.0):
        """Vertical load Fz >= 0 [N].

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
        Fz = (self.elastic(rho, gamma, omega, Fx, Fy) + self.damping * rho_dot
              + self.bottoming(rho))
        xp = _xp(Fz, rho)
        Fz = xp.where(rho > 0.0, Fz, 0.0)                               # no contact, no load
        Fz = xp.fmax(Fz, 0.0)                                           # the road only pushes
        if type(Fz) in _SCALARS or np.ndim(Fz) == 0:
            return float(Fz) if math.isfinite(Fz) else 0.0
        return np.where(np.isfinite(Fz), Fz, 0.0)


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


def _xp(*values):
    """Return the math backend for ``values``: PY if all are scalars, else NP.

    Plain floats are recognised without ``np.ndim`` (~1 µs each: the node's per-step path).
    """
    for v in values:
        if type(v) not in _SCALARS and np.ndim(v) != 0:
            return backend.NP
    return backend.PY
