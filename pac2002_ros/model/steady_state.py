"""Steady-state PAC2002 / MF 5.2 evaluation: orchestration only (spec §3).

``evaluate`` is the library call (named outputs), ``mfeval`` the MFeval-shaped one (N x 30
array), ``forces`` the fast call used by the transient models and the node.  Rows are
evaluated with plain floats for small N (backend ``PY``) and with numpy in cache-sized chunks
for large N (backend ``NP``); both run the same formula code.

With the compiled kernels (``kernels.py``, extra ``fast``) ``evaluate`` and ``mfeval`` take a
lean path: the settings of a call (mode, mirroring, kernel, packed parameters) are resolved
once per TireParams object and cached (``_Plan``), the inputs are copied once into the
kernel's rows, one compiled loop evaluates the rows (parallel for long batches) and one
compiled pass (``_post_rows``) checks the inputs and finishes the outputs.  Same results as
the pure-Python path (tests: test_front_end.py, test_kernels.py).
"""

from __future__ import annotations

import functools
import math
import operator
import threading
from typing import Any, NamedTuple

import numpy as np
import numpy.typing as npt

from pac2002_ros.errors import ModelInputError
from pac2002_ros.model import extras, fx, fy, kernels, mx_my, mz, specialize, turn_slip
from pac2002_ros.model.backend import NP, PY
from pac2002_ros.model.common import EPS_M, preprocess, rolling_radius
from pac2002_ros.model.modes import Mode

Array = npt.NDArray[np.float64]

COLUMNS = ('Fx', 'Fy', 'Fz', 'Mx', 'My', 'Mz', 'kappa', 'alpha', 'gamma', 'phit', 'Vx', 'P',
           'Re', 'rho', '2a', 't', 'mux', 'muy', 'omega', 'Rl', '2b', 'Mzr', 'Cx', 'Cy', 'Cz',
           'Kya', 'sigmax', 'sigmay', 'instKya', 'Kxk')
"""Output columns, MFeval order and names (spec §3.16): the public CSV contract."""

SMALL_N = 24        # up to this many rows: plain-float backend (per-call latency)
CHUNK = 8192        # numpy chunk length (keeps temporaries in cache)
_RE_TOL = 1e-9      # E23 stopping rule
_RE_MAXIT = 100


class Outputs(NamedTuple):
    """The 30 steady-state outputs (spec §3.16), each an (N,) array; ISO-W, SI units."""

    Fx: Array
    Fy: Array
    Fz: Array
    Mx: Array
    My: Array
    Mz: Array
    kappa: Array
    alpha: Array
    gamma: Array
    phit: Array
    Vx: Array
    P: Array
    Re: Array
    rho: Array
    a2: Array
    t: Array
    mux: Array
    muy: Array
    omega: Array
    Rl: Array
    b2: Array
    Mzr: Array
    Cx: Array
    Cy: Array
    Cz: Array
    Kya: Array
    sigmax: Array
    sigmay: Array
    instKya: Array
    Kxk: Array

    def as_array(self) -> Array:
        """Return the (N, 30) matrix in MFeval column order."""
        return np.column_stack(self)


class Forces(NamedTuple):
    """What the transient models need from one steady-state evaluation; (N,) arrays."""

    Fx: Array
    Fy: Array
    Mz: Array
    Mx: Array
    My: Array
    Kxk: Array       # pure-slip slip stiffness [N] (E35)
    Kya: Array       # pure-slip cornering stiffness [N/rad] (E44)
    mux: Array
    muy: Array       # zeroed at Fz = 0 (E55)
    a: Array         # half contact length [m] (E114)
    sigmax: Array    # relaxation lengths [m] (E120, E121)
    sigmay: Array
    Re: Array
    Rl: Array
    Mzr: Array
    t: Array
    Mzphi: Array     # spin moment Drphi [N m] (E71)
    Mzphi_inf: Array  # (E67)


class Solved(NamedTuple):
    """What ``_solve`` returns: the 30 ``Outputs`` (same names and order) and four internals.

    Named so that adding a field is one edit; the kernel generator scalar-replaces it
    (generated kernels return the plain tuple in this order).
    """

    Fx: Any
    Fy: Any
    Fz: Any
    Mx: Any
    My: Any
    Mz: Any
    kappa: Any
    alpha: Any
    gamma: Any
    phit: Any
    Vx: Any
    P: Any
    Re: Any
    rho: Any
    a2: Any
    t: Any
    mux: Any
    muy: Any
    omega: Any
    Rl: Any
    b2: Any
    Mzr: Any
    Cx: Any
    Cy: Any
    Cz: Any
    Kya: Any
    sigmax: Any
    sigmay: Any
    instKya: Any
    Kxk: Any
    a: Any           # half contact length [m] (E114)
    Mzphi: Any       # spin moment Drphi [N m] (E71)
    Mzphi_inf: Any   # (E67)
    alpha_p: Any     # processed alpha [rad] (P12), for instKya (E122)


_S = {name: i for i, name in enumerate(Solved._fields)}
_FORCE_IDX = tuple(_S[f] for f in Forces._fields)   # the Forces fields within Solved


def _omega_estimate(xp, P, pre, vector: bool):
    """Wheel speed and rolling radius when omega is not given (E23), MFeval's loop.

    The loop stops when ANY row has converged (MATLAB ``while`` on a vector); with
    Q_V1 = 0 (every known 5.2 file) Re does not depend on omega and this is exact.
    """
    if P.Q_V1 == 0.0:
        # Re independent of omega: the loop ends after its second pass with exactly this
        Re, R_om = rolling_radius(xp, P, pre.uFz, 0.0, pre.dpi)
        return Re, R_om, xp.div(pre.ukappa * pre.Vcx + pre.Vcx, Re)    # E23 [B 2.5]
    R0 = P.UNLOADED_RADIUS
    Re = 0.965 * R0 + 0.0 * pre.Vcx
    Re_old = R0
    R_om = R0
    omega = 0.0 * pre.Vcx
    for _ in range(_RE_MAXIT):
        diff = xp.abs(Re_old - Re) > _RE_TOL
        if not (bool(np.all(diff)) if vector else diff):
            break
        Re_old = Re
        omega = xp.div(pre.ukappa * pre.Vcx + pre.Vcx, Re)              # E23 [B 2.5]
        Re, R_om = rolling_radius(xp, P, pre.uFz, omega, pre.dpi)
    return Re, R_om, omega


def _solve(xp, P, M: Mode, Fz, kappa, alpha, gamma, phit, Vx, p, omega, phi=None,
           vector=False) -> tuple:
    """All steady-state quantities for rows of one backend; see COLUMNS (+ Mzphi, Mzphi_inf)."""
    pre = preprocess(xp, P, M, Fz, kappa, alpha, gamma, phit, Vx, p)
    if omega is not None:                                               # E22
        omega_out = omega + EPS_M
        Re, R_om = rolling_radius(xp, P, pre.uFz, omega_out, pre.dpi)
        omega_ts = omega
    else:
        Re, R_om, omega_out = _omega_estimate(xp, P, pre, vector)
        omega_ts = omega_out
    spin = turn_slip.spin(xp, P, M, pre, omega_ts, phi) if M.turn_slip else turn_slip.NO_SPIN
    if M.camber_scale:                                                  # §4 #1 (pac2002)
        g_x, gs_x = pre.gamma * P.LGAX, pre.gamma_s * P.LGAX
        gs_y = pre.gamma_s * P.LGAY
        g_z, gs_z = pre.gamma * P.LGAZ, pre.gamma_s * P.LGAZ
    else:
        g_x, gs_x, gs_y, g_z, gs_z = pre.gamma, pre.gamma_s, pre.gamma_s, pre.gamma, pre.gamma_s
    fx0 = fx.pure_fx(xp, P, M, pre, spin.zeta1, g_x)
    fy0 = fy.pure_fy(xp, P, M, pre, spin, gs_y)
    if M.combined:
        Fx = fx.combined_fx(xp, P, M, pre, fx0.Fx0, gs_x)
        cfy = fy.combined_fy(xp, P, M, pre, fy0.Fy0, fy0.muy, spin.zeta2, gs_y)
        Fy, SVyk, Gyk = cfy.Fy, cfy.SVyk, cfy.Gyk
    else:                                                               # file USE_MODE 3
        Fx, Fy, SVyk, Gyk = fx0.Fx0, fy0.Fy0, 0.0, 1.0
    mzc = mz.coefficients(xp, P, M, pre, fy0, spin, Gyk, g_z, gs_z)
    mzr = mz.aligning_moment(xp, P, M, pre, mzc, fx0.Kxk, Fx, Fy, SVyk, g_z)
    Mz = mzr.Mz
    Mx = mx_my.overturning_moment(xp, P, pre, Fy)
    My = mx_my.rolling_resistance(xp, P, pre, Fx)
    if not M.fx_on:                                                     # file USE_MODE 0, 2
        Fx = My = 0.0 * Fx
    if not M.fy_on:                                                     # file USE_MODE 0, 1
        Fy = Mx = Mz = 0.0 * Fy
    a = extras.contact_half_length(xp, P, pre.uFz, pre.dpi)
    rho, Rl, Cz = extras.deflection(xp, P, pre.Fz_low, R_om, omega_out, Fx, Fy, pre.dpi)
    Cx, Cy = extras.carcass_stiffness(P, pre.dfz, pre.dpi)
    sigmax, sigmay = extras.relaxation_lengths(xp, P, pre.Fz, pre.dfz, pre.Fz0p, pre.gamma)
    return Solved(Fx, Fy, pre.uFz, Mx, My, Mz, pre.kappa_out, pre.alpha_out, gamma, pre.phit, Vx,
                  pre.p, Re, rho, 2.0 * a, mzr.t, fx0.mux, fy0.muy, omega_out, Rl, P.WIDTH,
                  mzr.Mzr, Cx, Cy, Cz, fy0.Kya, sigmax, sigmay, 0.0, fx0.Kxk, a, mzc.Mzphi,
                  mzc.Mzphi_inf, pre.alpha)


_NCOL = len(Solved._fields)  # 30 outputs + a, Mzphi, Mzphi_inf, processed alpha
SPECIALIZE = True  # plain-float rows use the kernel compiled for the tyre (specialize.py)


def compiled(P, M: Mode, root: str, pick: tuple[int, ...] | None = None):
    """Return the kernel of formula function ``root`` for (P, M), compiled now (None: off).

    For long-lived callers (a wheel of a transient model); see ``specialize.kernel``.
    """
    fn = None
    for _ in range(specialize.WARMUP if SPECIALIZE else 0):
        fn = specialize.kernel(P, M, pick, root)
    return fn


def _kernel(P, M: Mode, pick: tuple[int, ...] | None = None):
    """Return the plain-float solver for (P, M): the specialised kernel once warm.

    With ``pick`` the solver returns only those outputs (a kernel compiled for them, or
    ``_solve`` followed by the selection).
    """
    if SPECIALIZE:
        fn = specialize.kernel(P, M, pick)
        if fn is not None:
            return fn
    if pick is None:
        return _solve
    select = operator.itemgetter(*pick)

    def solve(*args):
        return select(_solve(*args))
    return solve


def _row(solve, P, M: Mode, *args, pick: tuple[int, ...] | None = None) -> tuple:
    """Evaluate one row on plain floats, falling back to numpy on a float overflow.

    Absurd but finite inputs (1e300) make Python raise where numpy returns inf/nan; such a
    row is evaluated on the numpy backend instead (IEEE semantics, then sanitised).
    ``pick``: the output indices ``solve`` returns (None: all).
    """
    try:
        return solve(PY, P, M, *args)
    except (ValueError, OverflowError, ZeroDivisionError):
        with np.errstate(all='ignore'):
            vals = [np.array([np.nan if a is None else a], dtype=float) for a in args]
            none = [a is None for a in args]
            res = _solve(NP, P, M, *(None if n else v for v, n in zip(vals, none, strict=True)),
                         vector=True)
        out = tuple(float(np.ravel(r)[0]) for r in res)
        return out if pick is None else tuple(out[i] for i in pick)


def _rows_compiled(params, M: Mode, cols: Array, omega_given: bool, phi) -> Array:
    """``_rows`` on the compiled kernel (kernels.py): one loop over the rows, parallel if long."""
    n = cols.shape[1]
    mod = kernels.steady_kernel(params, M, omega_given, phi is not None)
    X = cols if omega_given else cols[:7]
    if phi is not None:
        X = np.concatenate((X, np.asarray(phi, dtype=float).reshape(1, n)))
    out = np.empty((n, _NCOL))              # row-major: each row's outputs written at once
    (kernels.parallel(mod) if n >= kernels.PARALLEL_N else mod.batch)(X, kernels.pack(params),
                                                                       out)
    return out.T                            # the (34, N) view of _rows


def _rows(params, M: Mode, cols: Array, omega_given: bool, phi) -> Array:
    """Evaluate all rows of the (8, N) input array; returns a (34, N) float array."""
    n = cols.shape[1]
    per_row = not hasattr(params, 'FNOMIN')
    if per_row and len(params) != n:
        raise ModelInputError(f'{len(params)} parameter sets for {n} rows')
    if not per_row and kernels.available():
        return _rows_compiled(params, M, cols, omega_given, phi)
    if n <= SMALL_N or per_row:
        lists = cols.tolist()
        phis = phi.tolist() if phi is not None else None
        rows = []
        solve = None if per_row else _kernel(params, M)
        for i, (Fz, k, a, g, pt, vx, p, om) in enumerate(zip(*lists, strict=True)):
            P = params[i] if per_row else params
            rows.append(_row(solve or _kernel(P, M), P, M, Fz, k, a, g, pt, vx, p,
                             om if omega_given else None, phis[i] if phis is not None else None))
        return np.array(rows, dtype=float).T
    out = np.empty((_NCOL, n))
    with np.errstate(all='ignore'):
        for s in range(0, n, CHUNK):
            sl = slice(s, min(s + CHUNK, n))
            Fz, k, a, g, pt, vx, p, om = (c[sl] for c in cols)
            res = _solve(NP, params, M, Fz, k, a, g, pt, vx, p, om if omega_given else None,
                         phi[sl] if phi is not None else None, vector=True)
            for j, r in enumerate(res):
                out[j, sl] = r
    return out


_NDARRAY = np.ndarray
_INPUT_NAMES = ('Fz', 'kappa', 'alpha', 'gamma', 'phit', 'Vx', 'P', 'omega')


def _inputs(Fz, kappa, alpha, gamma, phit, Vx, P, omega, params,
            check: bool = True) -> tuple[Array, bool]:
    """Broadcast inputs into one (8, N) float array; apply the column-sum rules of spec §3.1.

    ``check=False`` leaves the finiteness test to the caller (:func:`_check_finite`; the
    compiled front end folds it into its post-processing pass).
    """
    P0 = params[0] if not hasattr(params, 'FNOMIN') else params
    vals = (Fz, kappa, alpha, gamma, phit, P0.LONGVL if Vx is None else Vx,
            P0.INFLPRES if P is None else P, 0.0 if omega is None else omega)
    try:
        n = 0
        for v in vals:
            s = (v.size if isinstance(v, np.ndarray) else 1 if isinstance(v, (int, float))
                 else np.size(v))
            if s > n:
                n = s
        X = np.empty((8, n))
        i = 0
        for v in vals:
            if isinstance(v, np.ndarray) and v.ndim > 1:
                v = v.ravel()
            X[i] = v
            i += 1
    except (ValueError, TypeError) as err:
        raise ModelInputError(f'inputs cannot be broadcast to one row count: {err}') from None
    if check:
        _check_finite(X)
    if P is not None and X[6].sum() == 0.0:                             # §3.1 column-sum rule
        X[6] = P0.INFLPRES
    omega_given = omega is not None and X[7].sum() != 0.0
    return X, omega_given


def _check_finite(X: Array) -> None:
    """Raise ModelInputError naming every input row of X that holds a NaN or Inf."""
    total = float(X.sum())       # finite unless some input is NaN/Inf (or the sum overflows)
    if not total - total == 0.0 and not np.isfinite(X).all():
        bad = [name for name, row in zip(_INPUT_NAMES, X, strict=False)
               if not np.isfinite(row).all()]
        raise ModelInputError(f'input {", ".join(bad)} contains NaN or Inf')


@functools.lru_cache(maxsize=64)
def _resolve_mode(mode, preset: str, use_mode) -> Mode:
    M = Mode.from_code(mode, preset) if not isinstance(mode, Mode) else mode
    return M.with_use_mode(use_mode) if use_mode is not None else M


def mirrored(params, side: str | None, use_mode: int | None = None) -> bool:
    """Whether the tyre is used mirrored (spec §1.5): ``side`` differs from TYRESIDE.

    ``side`` is 'left' or 'right' (None: as measured); 'UNKNOWN' counts as LEFT [C].  A
    negative file USE_MODE also mirrors [A].
    """
    flip = use_mode is not None and use_mode < 0
    if side is None:
        return flip
    s = side.upper()
    if s not in ('LEFT', 'RIGHT'):
        raise ModelInputError(f"side must be 'left' or 'right', got {side!r}")
    measured = 'RIGHT' if str(getattr(params, 'TYRESIDE', 'LEFT')).upper() == 'RIGHT' else 'LEFT'
    return flip != (s != measured)


_MIRROR_INPUTS = tuple(_INPUT_NAMES.index(n) for n in ('alpha', 'gamma', 'phit'))  # E10
_MIRROR_OUTPUTS = tuple(_S[n] for n in ('Fy', 'Mx', 'Mz', 'Mzr'))                  # E11
_MIRROR_ECHO = tuple(_S[n] for n in ('alpha', 'gamma', 'phit', 'alpha_p'))  # echoed inputs


def _sanitize(out: Array) -> Array:
    """Documented last-resort clamp: a non-finite value becomes 0 (never seen in tests) [R].

    [R] pinned by test_last_resort_clamp_zeroes_non_finite_values.
    """
    total = float(out.sum())
    if not total - total == 0.0 and not np.isfinite(out).all():
        out = np.where(np.isfinite(out), out, 0.0)
    return out


def evaluate(params, Fz, kappa, alpha, gamma=0.0, phit=0.0, Vx=None, P=None, omega=None,
             mode: int | Mode = 111, preset: str = 'mfeval', use_mode: int | None = None,
             side: str | None = None, *, _finite: bool = True) -> Outputs:
    """Steady-state forces, moments and extras for N input rows (spec §3).

    Parameters
    ----------
    params : TireParams
        Tyre parameters (SI), e.g. from ``read_tir``.
    Fz : array_like
        Vertical load [N] (negative values are treated as 0).
    kappa : array_like
        Longitudinal slip [-] (ISO: < 0 braking).
    alpha : array_like
        Slip angle [rad] (ISO-W: alpha > 0 gives Fy < 0).
    gamma : array_like
        Inclination angle [rad].
    phit : array_like
        Turn slip [1/m] (used with turn-slip modes).
    Vx : array_like, optional
        Longitudinal speed of the wheel centre [m/s]; default LONGVL.
    P : array_like, optional
        Inflation pressure [Pa]; default INFLPRES (also if it sums to 0, spec §3.1).
    omega : array_like, optional
        Wheel spin rate [rad/s]; estimated from kappa and Vx if absent or summing to 0.
    mode : int or Mode
        MFeval useMode HTU (111, 121, 211, 112, ...; spec §3.1) or a Mode.
    preset : str
        ``'mfeval'`` (reference semantics) or ``'pac2002'`` (Adams/seed switches, spec §4).
    use_mode : int, optional
        File USE_MODE channel selection (0..4, spec §2.5), e.g. ``params.USE_MODE``;
        negative mirrors the tyre.
    side : {'left', 'right'}, optional
        Side of the vehicle the tyre is mounted on; mirrored (E10-E11) if it differs from
        the file's TYRESIDE.

    Returns
    -------
    Outputs
        The 30 outputs of spec §3.16 as (N,) arrays (``a2`` = 2a, ``b2`` = 2b).
    """
    plan = _plan(params, mode, preset, use_mode, side)
    if plan.single and kernels.available():
        cols, omega_given = (_columns(plan, Fz, kappa, alpha, gamma, phit, Vx, P, omega)
                             or _inputs(Fz, kappa, alpha, gamma, phit, Vx, P, omega, params,
                                        check=False))
        return tuple.__new__(Outputs, _finish_compiled(plan, cols, omega_given, _finite))
    cols, omega_given = _inputs(Fz, kappa, alpha, gamma, phit, Vx, P, omega, params)
    return tuple.__new__(Outputs, _finish(plan, cols, omega_given, _finite))


class _Plan:
    """What one (params, mode, preset, use_mode, side) resolves to, cached for repeated calls.

    ``mods`` holds the compiled solver modules by ``omega_given`` (loaded on first use).
    """

    __slots__ = ('M', 'flip', 'mods', 'p0', 'pa', 'params', 'single', 'vx0')

    def __init__(self, params, M: Mode, flip: bool) -> None:
        self.params, self.M, self.flip = params, M, flip
        self.single = hasattr(params, 'FNOMIN')     # one TireParams (else one per row)
        P0 = params if self.single else params[0]
        self.vx0, self.p0 = P0.LONGVL, P0.INFLPRES
        self.mods: dict[bool, Any] = {}
        self.pa = None

    def module(self, omega_given: bool):
        """Return the compiled ``_solve`` module of this plan (loaded once, then cached)."""
        mod = self.mods.get(omega_given)
        if mod is None:
            self.pa = kernels.pack(self.params)     # before the module: another thread may
            mod = kernels.steady_kernel(self.params, self.M, omega_given)   # read both
            self.mods[omega_given] = mod
        return mod


_PLANS: dict[tuple, _Plan] = {}


def _plan(params, mode, preset: str, use_mode, side) -> _Plan:
    """Return the cached :class:`_Plan` of one call's settings (bad mode or side: raise)."""
    key = (id(params), mode, preset, use_mode, side)
    hit = _PLANS.get(key)
    if hit is not None and hit.params is params:
        return hit
    plan = _Plan(params, _resolve_mode(mode, preset, use_mode), mirrored(params, side, use_mode))
    if plan.single:                     # TireParams are frozen; a list of them is not cached
        if len(_PLANS) > 256:
            _PLANS.clear()
        _PLANS[key] = plan
    return plan


def _columns(plan: _Plan, Fz, kappa, alpha, gamma, phit, Vx, P, omega):
    """:func:`_inputs` for the common call, unchecked; None where it could differ.

    N is taken from Fz (a float or a non-empty 1-D array) and every input assigned to its row
    as :func:`_inputs` assigns it; anything that does not fit (other lengths, N-D arrays
    not broadcastable to the row, strings) returns None and the general :func:`_inputs`
    handles (and reports) it.  Returns ``(X, omega_given)`` with X (7, N) when omega is not
    given (the kernel's rows), (8, N) when it is.
    """
    c = Fz.__class__
    if c is _NDARRAY:
        if Fz.ndim != 1 or not Fz.shape[0]:
            return None
        n = Fz.shape[0]
    elif c is float or c is int:
        n = 1
    else:
        return None
    try:
        if omega is None:
            X = np.empty((7, n))
        else:
            X = np.empty((8, n))
            X[7] = omega
        X[0] = Fz
        X[1] = kappa
        X[2] = alpha
        X[3] = gamma
        X[4] = phit
        X[5] = plan.vx0 if Vx is None else Vx
        X[6] = plan.p0 if P is None else P
    except (ValueError, TypeError):
        return None
    if P is not None and X[6].sum() == 0.0:                             # §3.1 column-sum rule
        X[6] = plan.p0
    return X, omega is not None and X[7].sum() != 0.0


def _finish(plan: _Plan, cols: Array, omega_given: bool, finite: bool) -> Array:
    """Rows of the checked (8, N) inputs -> the (30, N) outputs, on the pure-Python path."""
    M, flip = plan.M, plan.flip
    if flip:
        cols[_MIRROR_INPUTS, :] *= -1.0                                 # E10
    full = _rows(plan.params, M, cols, omega_given, None)
    if flip:
        full[_MIRROR_OUTPUTS + _MIRROR_ECHO, :] *= -1.0                 # E11
    out = full[:30]
    muy = _S['muy']
    if M.limits and out[muy].min() < 0.0:                               # §3.15.6 muy rule
        out[muy] = np.abs(out[muy])
    out[_S['instKya']] = _inst_kya(out[_S['Fy']], full[_S['alpha_p']], out[_S['Kya']])
    if finite:
        out = _sanitize(out)
    return out


def _finish_compiled(plan: _Plan, cols: Array, omega_given: bool, finite: bool) -> Array:
    """As :func:`_finish` on the compiled kernel, the post-processing in one compiled pass.

    The input check runs after the kernel (which is IEEE-safe on any input): one compiled
    call (:func:`_post_rows`) tests the inputs, applies the muy rule, E122 and the clamp.
    """
    rows, n = cols.shape
    if plan.flip:
        cols[_MIRROR_INPUTS, :] *= -1.0                                 # E10
    mod = plan.mods.get(omega_given) or plan.module(omega_given)
    X = cols if omega_given or rows == 7 else cols[:7]
    out = np.empty((n, _NCOL))              # row-major: each row's outputs written at once
    (kernels.parallel(mod) if n >= kernels.PARALLEL_N else mod.batch)(X, plan.pa, out)
    if plan.flip:
        out[:, _MIRROR_OUTPUTS + _MIRROR_ECHO] *= -1.0                  # E11
    post = _post()
    if post(cols, out, plan.M.limits, finite):
        _check_finite(cols)                 # raises, naming the inputs
        post(_NO_INPUTS, out, plan.M.limits, finite)    # (defensive: finish unchecked)
    return out.T[:30]


_NO_INPUTS = np.zeros((1, 1))


def _inst_kya_q(F0: float, F1: float, a0: float, a1: float, K0: float) -> float:
    """E122 between two consecutive rows: dFy/dalpha, or Kya where the quotient is not finite.

    Plain floats: the small-N path calls it from Python, the compiled front end compiles it
    (numba, :func:`_post`).  x/0 (±Inf or NaN in MFeval) is not finite either.
    """
    d = a1 - a0
    q = (F1 - F0) / d if d != 0.0 else math.inf
    return q if q - q == 0.0 else K0                                    # finite test


_FY, _ALPHA_P, _KYA, _MUY, _INSTKYA = (_S[n] for n in ('Fy', 'alpha_p', 'Kya', 'muy',
                                                        'instKya'))


def _zero_sum(a) -> float:
    """Sum of ``a * 0`` over a flat array: 0 if every value is finite, NaN otherwise.

    Compiled with reassociation only (a vectorised reduction; NaN/Inf semantics kept).
    """
    z = 0.0
    for i in range(a.shape[0]):
        z += a[i] * 0.0
    return z


def _post_rows(X, out, limits: bool, finite: bool) -> int:
    """Finish the kernel's (N, 34) rows ``out`` in place: the compiled front end's pass.

    Returns 1 (``out`` untouched) when the inputs X (rows, N) hold a NaN or Inf, else 0
    after: the §3.15.6 muy rule (if ``limits``), instKya (E122, :func:`_inst_kya_q`) and,
    if ``finite``, the last-resort clamp of :func:`_sanitize` on the 30 outputs (needed only
    when some raw output is not finite: instKya and |muy| of finite rows are finite).  Same
    results as the numpy steps of :func:`_finish`; one pass over the rows (compiled by
    :func:`_post`).
    """
    if _zero_sum(X.reshape(X.size)) != 0.0:
        return 1
    n = out.shape[0]
    z, low, nan = 0.0, 0.0, False
    for i in range(n):
        row = out[i]
        z += _zero_sum(row)
        v = row[_MUY]
        if v != v:
            nan = True
        elif v < low:
            low = v
        if i > 0:
            prev = out[i - 1]
            prev[_INSTKYA] = _inst_kya_q(prev[_FY], row[_FY], prev[_ALPHA_P], row[_ALPHA_P],
                                         prev[_KYA])
    if n > 1:
        out[n - 1, _INSTKYA] = out[n - 2, _INSTKYA]
    elif n == 1:
        out[0, _INSTKYA] = 0.0
    if limits and low < 0.0 and not nan:    # §3.15.6: np.min(muy) < 0 (NaN: no)
        for i in range(n):
            out[i, _MUY] = abs(out[i, _MUY])
    if finite and z != 0.0:                 # some raw value not finite: the clamp
        for i in range(n):
            for j in range(30):
                v = out[i, j]
                if v - v != 0.0:
                    out[i, j] = 0.0
    return 0


_POST: list = []
_POST_LOCK = threading.Lock()


def _post():
    """Return :func:`_post_rows` compiled (numba; one signature, nothing compiles later).

    Compiled on the first compiled ``evaluate``/``mfeval`` of a process and cached on disk
    by numba (next to this file, else numba's user cache; without a writable place it is
    compiled per process); about 1 s the first time on a machine, milliseconds after.
    """
    if _POST:
        return _POST[0]
    with _POST_LOCK:
        if not _POST:
            from numba import njit
            from numba.extending import register_jitable

            register_jitable(_inst_kya_q)
            register_jitable(fastmath={'reassoc'})(_zero_sum)
            opts = dict(error_model='numpy', nogil=True)
            try:
                disp = njit(cache=True, **opts)(_post_rows)
            except RuntimeError:        # numba: no writable cache location for this file
                disp = njit(**opts)(_post_rows)
            disp.compile('int64(float64[:, ::1], float64[:, ::1], boolean, boolean)')
            disp.disable_compile()
            _POST.append(disp)
    return _POST[0]


def _inst_kya(Fy: Array, alpha: Array, Kya: Array) -> Array:
    """Instantaneous cornering stiffness dFy/dalpha between consecutive rows (E122).

    Uses the processed alpha; where the difference quotient is not finite (equal
    consecutive alphas: MFeval gives ±Inf/NaN) the analytic Kya is returned instead, so the
    column is always finite [R] (pinned by test_instantaneous_kya_falls_back_to_kya).
    """
    n = Fy.shape[0]
    if n == 1:
        return np.zeros(1)
    if n <= SMALL_N:
        F, a, K = Fy.tolist(), alpha.tolist(), Kya.tolist()
        k = [_inst_kya_q(F[i], F[i + 1], a[i], a[i + 1], K[i]) for i in range(n - 1)]
        k.append(k[-1])
        return np.array(k)
    with np.errstate(all='ignore'):
        k = np.diff(Fy) / np.diff(alpha)
    k = np.where(np.isfinite(k), k, Kya[:-1])
    return np.append(k, k[-1])


def mfeval(tir_or_params, inputs, mode: int = 111, preset: str = 'mfeval') -> Array:
    """MFeval-shaped call: ``inputs`` (N, 6..8) = [Fz kappa alpha gamma phit Vx (P) (omega)].

    Returns the (N, 30) output matrix in MFeval's column order (spec §3.16, ``COLUMNS``).
    ``tir_or_params`` is a path to a .tir file or a TireParams.
    """
    from pac2002_ros.model.params import read_tir

    params = read_tir(tir_or_params) if isinstance(tir_or_params, (str, bytes)) or hasattr(
        tir_or_params, '__fspath__') else tir_or_params
    x = np.asarray(inputs, dtype=float)
    if x.ndim != 2 or not 6 <= x.shape[1] <= 8:
        raise ModelInputError(f'inputs must be an (N, 6..8) array, got shape {x.shape}')
    plan = _plan(params, mode, preset, None, None)
    fast = plan.single and kernels.available()
    n, k = x.shape
    rows = 8 if k == 8 or not fast else 7   # as _inputs builds it (compiled: omega if given)
    cols = np.empty((rows, n))
    for s in range(0, n, CHUNK):            # x transposed in cache-sized blocks (2.5x faster)
        cols[:k, s:s + CHUNK] = x[s:s + CHUNK].T
    if k < 7 or cols[6].sum() == 0.0:                                   # §3.1 column-sum rule
        cols[6] = plan.p0
    if rows == 8 and k < 8:
        cols[7] = 0.0                       # omega not given
    omega_given = k == 8 and cols[7].sum() != 0.0
    if not fast:
        _check_finite(cols)
    return (_finish_compiled if fast else _finish)(plan, cols, omega_given, True).T


def forces(params, Fz, kappa, alpha, gamma=0.0, phit=0.0, Vx=None, omega=None, phi=None,
           mode: Mode | None = None, mirror: bool = False) -> Forces:
    """Fast steady-state evaluation for the transient models (one call per step).

    Same formulas as :func:`evaluate`; ``omega`` [rad/s] is used whenever given (no
    column-sum rule), ``phi`` [1/m] overrides the spin of E25-E29 (transient spin, E144).
    ``params`` may be one TireParams or a sequence with one per row.  Default mode:
    ``Mode.transient()``.  ``mirror`` applies E10-E11 (see :func:`mirrored`).
    """
    M = Mode.transient() if mode is None else mode
    cols, _ = _inputs(Fz, kappa, alpha, gamma, phit, Vx, None, omega, params)
    ph = None if phi is None else np.broadcast_to(np.asarray(phi, float),
                                                  cols[0].shape).ravel().copy()
    if mirror:
        cols[_MIRROR_INPUTS, :] *= -1.0                                 # E10
        ph = None if ph is None else -ph
    out = _rows(params, M, cols, omega is not None, ph)
    if mirror:
        out[(*_MIRROR_OUTPUTS, _S['Mzphi']), :] *= -1.0               # E11 (+ Mzphi)
    out = _sanitize(out)
    return Forces(*(out[i] for i in _FORCE_IDX))


def _finite(vals: tuple) -> tuple:
    """``vals`` with every non-finite value replaced by 0 (the last-resort clamp of _sanitize)."""
    s = sum(vals)
    if s - s == 0.0:                     # all finite (x - x == 0 is False only for NaN/Inf)
        return vals
    return tuple(v if v - v == 0.0 else 0.0 for v in vals)


def forces_row(P, M: Mode, Fz: float, kappa: float, alpha: float, gamma: float, phit: float,
               Vx: float, omega: float, phi: float | None = None) -> tuple[Any, ...]:
    """One row on the plain-float backend: the Forces fields as a tuple of floats.

    For per-wheel loops in the transient models (no array overhead).  Inputs must be finite.
    """
    if kernels.available():
        mod = kernels.steady_kernel(P, M, omega is not None, phi is not None, _FORCE_IDX)
        args = [x for x in (omega, phi) if x is not None]
        return _finite(mod.kernel(kernels.pack(P), Fz, kappa, alpha, gamma, phit, Vx,
                                  float(P.INFLPRES), *args))
    return _finite(_row(_kernel(P, M, _FORCE_IDX), P, M, Fz, kappa, alpha, gamma, phit, Vx,
                        P.INFLPRES, omega, phi, pick=_FORCE_IDX))


def forces_solver(P, M: Mode):
    """Return ``forces_row`` bound to (P, M): ``f(Fz, kappa, alpha, gamma, phit, Vx, omega, phi)``.

    The per-tyre kernel is compiled now, so a long-lived caller (a wheel of a transient
    model) skips the per-call kernel look-up.  With numba (kernels.py) the compiled kernel
    of the mode is bound with the packed parameters; the variant for ``phi`` given is
    loaded now when the mode has turn slip (the transient models pass phi exactly then).
    """
    if kernels.available():
        pa = kernels.pack(P)
        p_in = float(P.INFLPRES)
        k_none = kernels.steady_kernel(P, M, True, False, _FORCE_IDX).kernel
        k_phi = kernels.steady_kernel(P, M, True, True, _FORCE_IDX).kernel if M.turn_slip \
            else None

        def row_nb(Fz, kappa, alpha, gamma, phit, Vx, omega, phi=None):
            if omega is None:
                return forces_row(P, M, Fz, kappa, alpha, gamma, phit, Vx, omega, phi)
            if phi is None:
                return _finite(k_none(pa, Fz, kappa, alpha, gamma, phit, Vx, p_in, omega))
            if k_phi is None:
                return forces_row(P, M, Fz, kappa, alpha, gamma, phit, Vx, omega, phi)
            return _finite(k_phi(pa, Fz, kappa, alpha, gamma, phit, Vx, p_in, omega, phi))
        return row_nb
    kern = compiled(P, M, 'steady_state._solve', _FORCE_IDX)
    if kern is None:
        return functools.partial(forces_row, P, M)
    p = P.INFLPRES

    def row(Fz, kappa, alpha, gamma, phit, Vx, omega, phi=None):
        try:
            vals = kern(PY, P, M, Fz, kappa, alpha, gamma, phit, Vx, p, omega, phi)
        except (ValueError, OverflowError, ZeroDivisionError):
            return forces_row(P, M, Fz, kappa, alpha, gamma, phit, Vx, omega, phi)
        return _finite(vals)
    return row
