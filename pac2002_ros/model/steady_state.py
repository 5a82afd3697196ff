"""Steady-state PAC2002 / MF 5.2 evaluation: orchestration only (spec §3).

``evaluate`` is the library call (named outputs), ``mfeval`` the MFeval-shaped one (N x 30
array), ``forces`` the fast call used by the transient models and the node.  Rows are
evaluated with plain floats for small N (backend ``PY``) and with numpy in cache-sized chunks
for large N (backend ``NP``); both run the same formula code.

With the compiled kernels (``kernels.py``, extra ``fast``) ``evaluate`` and ``mfeval`` take a
lean path: the settings of a call (mode, mirroring, kernel, packed parameters) are resolved
once per TireParams object and cached (``_Plan``), and one compiled call (``front.py``) reads
the input rows where they are (no copy), checks them, evaluates the rows (in parallel for
long batches) and finishes the outputs into one (34, N) block, which ``Outputs`` wraps
without making its 30 field arrays until they are read.  Inputs the compiled call cannot
take (lists, N-D, ...) go through :func:`_inputs` first.  Same results as the pure-Python
path (tests: test_front_end.py, test_kernels.py).
"""

from __future__ import annotations

import functools
import math
import operator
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


OUTPUT_FIELDS = ('Fx', 'Fy', 'Fz', 'Mx', 'My', 'Mz', 'kappa', 'alpha', 'gamma', 'phit', 'Vx',
                 'P', 'Re', 'rho', 'a2', 't', 'mux', 'muy', 'omega', 'Rl', 'b2', 'Mzr', 'Cx',
                 'Cy', 'Cz', 'Kya', 'sigmax', 'sigmay', 'instKya', 'Kxk')
"""Attribute names of :class:`Outputs`: ``COLUMNS`` as identifiers (``a2`` = 2a, ``b2`` = 2b)."""


class Outputs:
    """The 30 steady-state outputs (spec §3.16) of N rows; ISO-W, SI units.

    Each field (``out.Fx``, ``out[k]``, iteration, unpacking) is a contiguous (N,) float
    array: a view of row k of the (30, N) block of the evaluation (``as_array().T`` holds the
    same values), made when the field is read, so one ``evaluate`` builds one array and no 30
    field objects.
    Fields are in MFeval column order (``COLUMNS``); the names are :data:`OUTPUT_FIELDS`.

    Tuple-like, as the NamedTuple it replaces: ``len`` (30), ``out[k]`` (a slice gives a
    tuple), iteration, ``_fields``, ``_asdict()``, ``_replace(**fields)`` (a new Outputs),
    ``_make(fields)`` and ``Outputs(Fx, Fy, ...)`` (30 arrays of one length, positional or by
    name; copied into a new block).  ``np.asarray(out)`` is the (30, N) block (a copy),
    ``as_array()`` the (N, 30) matrix.  Equal when every field is equal (``np.array_equal``).
    Not a ``tuple`` subclass; fields cannot be assigned (``out.Fx[:] = ...`` writes the block).
    """

    __slots__ = ('_a',)
    _fields = OUTPUT_FIELDS

    def __init__(self, *fields, **named) -> None:
        if len(fields) + len(named) != 30 or set(named) - set(OUTPUT_FIELDS[len(fields):]):
            raise TypeError(f'Outputs takes the 30 fields {OUTPUT_FIELDS} (positional or by '
                            f'name), got {len(fields)} positional and {sorted(named)}')
        rows = [*fields, *(named[f] for f in OUTPUT_FIELDS[len(fields):])]
        try:
            block = np.array(np.broadcast_arrays(*(np.asarray(r, dtype=float) for r in rows)))
        except ValueError as err:
            raise ValueError(f'Outputs fields must have one length: {err}') from None
        if block.ndim != 2:
            raise ValueError(f'Outputs fields must be 1-D arrays, got shape {block.shape[1:]}')
        self._a = block

    @classmethod
    def _make(cls, iterable) -> Outputs:
        """Return new Outputs from an iterable of the 30 fields (as ``NamedTuple._make``)."""
        return cls(*iterable)

    def _asdict(self) -> dict[str, Array]:
        """Return the fields by name, in order."""
        return dict(zip(OUTPUT_FIELDS, self._a, strict=False))

    def _replace(self, **fields) -> Outputs:
        """Return new Outputs with the given fields replaced (as ``NamedTuple._replace``)."""
        bad = set(fields) - set(OUTPUT_FIELDS)
        if bad:
            raise ValueError(f'Got unexpected field names: {sorted(bad)!r}')
        return Outputs(*(fields.get(f, r) for f, r in zip(OUTPUT_FIELDS, self._a,
                                                          strict=False)))

    def as_array(self) -> Array:
        """Return the (N, 30) matrix in MFeval column order (a new C-ordered array)."""
        return self._a[:30].T.copy()

    def __array__(self, dtype=None, copy=None) -> np.ndarray:
        block = self._a[:30]
        if copy is False:           # numpy 2: a view or an error
            if dtype is not None and np.dtype(dtype) != block.dtype:
                raise ValueError(f'Outputs are float64, cannot view them as {dtype}')
            return block
        return np.array(block, dtype=dtype)

    def __len__(self) -> int:
        return 30

    def __getitem__(self, k):
        if k.__class__ is slice:
            return tuple(self._a[:30][k])
        return self._a[:30][k]

    def __iter__(self):
        return iter(self._a[:30])

    def __eq__(self, other) -> bool:
        if other.__class__ is not Outputs:
            return NotImplemented
        return np.array_equal(self._a[:30], other._a[:30])

    __hash__ = None     # type: ignore[assignment]  # mutable arrays

    def __reduce__(self):
        return _outputs_of, (np.array(self._a[:30]),)

    def __repr__(self) -> str:
        return 'Outputs(' + ', '.join(f'{f}={r!r}' for f, r in zip(OUTPUT_FIELDS, self._a,
                                                                 strict=False)) + ')'


def _field(j: int) -> property:
    def get(self) -> Array:
        return self._a[j]
    return property(get, doc=f'Column {j} ({COLUMNS[j]!r}, spec §3.16): an (N,) float array.')


for _j, _name in enumerate(OUTPUT_FIELDS):
    setattr(Outputs, _name, _field(_j))
del _j, _name

_new_object = object.__new__


def _outputs_of(block: Array) -> Outputs:
    """Wrap the (>= 30, N) float block ``block`` (not copied) as an :class:`Outputs`."""
    out = _new_object(Outputs)
    out._a = block
    return out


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
    plan = _PLANS.get((id(params), mode, preset, use_mode, side))
    if plan is None or plan.params is not params:
        plan = _plan(params, mode, preset, use_mode, side)
    if plan.single and kernels.available():
        # the compiled front (front.py): the input rows as they are, one compiled call;
        # anything but float arrays and numbers fails its argument types (general path)
        A, row = _NDARRAY, _row_of
        n = Fz.size if Fz.__class__ is A else 1
        if P is None or (P.sum() if P.__class__ is A else P) == 0.0:   # §3.1 column-sum rule
            p = None
        else:
            p = P if P.__class__ is A else row(P)
        if omega is None:
            omega_given = False
        elif omega.__class__ is A:
            omega_given = omega.sum() != 0.0                            # §3.1 column-sum rule
        else:                   # a number as an array; a list etc. fails the call below
            omega = row(omega)
            omega_given = omega.__class__ is not A or omega[0] != 0.0
        run = plan.run1 if omega_given else plan.run0
        if run is None or n >= kernels.PARALLEL_N:
            run = plan.runner(bool(omega_given), n)
        out = np.empty((_NCOL, n))
        try:
            rc = run(Fz if Fz.__class__ is A else row(Fz),
                     kappa if kappa.__class__ is A else row(kappa),
                     alpha if alpha.__class__ is A else row(alpha),
                     gamma if gamma.__class__ is A else _zero_row(gamma),
                     phit if phit.__class__ is A else _zero_row(phit),
                     Vx if Vx is None or Vx.__class__ is A else row(Vx),
                     p, omega if omega_given else None, plan.pa, out,
                     plan.flags2 if _finite else plan.flags)
        except Exception:       # not float rows (lists, N-D, masked, ...): numba refused them;
            rc = 1              # the general path below runs the front on clean rows
        if rc == 0:
            res = _new_object(Outputs)
            res._a = out
            return res
        X, omega_given = _inputs(Fz, kappa, alpha, gamma, phit, Vx, P, omega, params,
                                 check=False)
        return _outputs_of(_front_columns(plan, X, omega_given, _finite))
    cols, omega_given = _inputs(Fz, kappa, alpha, gamma, phit, Vx, P, omega, params)
    return _outputs_of(np.ascontiguousarray(_finish(plan, cols, omega_given, _finite)))


def _row_of(v):
    """Return a number input as an array of one value; anything else as it is."""
    c = v.__class__
    if c is float or c is int or c is _FLOAT64:
        return np.array((v,), dtype=float)
    return v


def _zero_row(v):
    """:func:`_row_of` for gamma and phit: None for +0 (the front's default; -0.0 is kept)."""
    c = v.__class__
    if c is float or c is int or c is _FLOAT64:
        if v == 0.0 and math.copysign(1.0, v) > 0.0:
            return None
        return np.array((v,), dtype=float)
    return v


_FLOAT64 = np.float64


def _parallel(plan: _Plan, mod):
    """``front_par`` of front module ``mod`` (compiled on its first long batch), None allowed."""
    from pac2002_ros.model.front import parallel

    par = parallel(mod)
    vx1, p1, z1 = plan.vx1, plan.p1, _ZERO1

    def run(Fz, kappa, alpha, gamma, phit, Vx, p, omega, P, out, flags):
        return par(Fz, kappa, alpha, z1 if gamma is None else gamma,
                   z1 if phit is None else phit, vx1 if Vx is None else Vx,
                   p1 if p is None else p, z1 if omega is None else omega, P, out, flags)
    return run


def _readonly(a: Array) -> Array:
    a.flags.writeable = False
    return a


_ZERO1 = _readonly(np.zeros(1))     # gamma, phit, omega of 0 for front_par


def _front_columns(plan: _Plan, X: Array, omega_given: bool, finite: bool) -> Array:
    """Run the compiled front on the rows of the (8, N) inputs of :func:`_inputs`: (34, N).

    Raises ModelInputError naming the inputs that hold a NaN or Inf.
    """
    n = X.shape[1]
    if n == 0:
        return np.empty((_NCOL, 0))
    run = plan.runner(omega_given, n)
    out = np.empty((_NCOL, n))
    rc = run(*X, plan.pa, out, plan.flags2 if finite else plan.flags)
    if rc != 0:
        _check_finite(X)                    # raises, naming the inputs
        raise ModelInputError(f'inputs rejected by the compiled front (code {rc})')
    return out


class _Plan:
    """What one (params, mode, preset, use_mode, side) resolves to, cached for repeated calls.

    ``fronts`` holds the compiled front modules (front.py) by ``omega_given``, loaded on
    first use, ``run0`` / ``run1`` their serial ``front`` (omega not given / given; None until
    loaded); ``flags`` the front's mirror (1) and muy-rule (4) bits, ``flags2`` with the
    clamp bit (2); ``vx1``, ``p1`` the default speed and pressure as read-only rows of one
    value (for ``front_par``, which takes no None).
    """

    __slots__ = ('M', 'flags', 'flags2', 'flip', 'fronts', 'p0', 'p1', 'pa', 'params',
                 'run0', 'run1', 'single', 'vx0', 'vx1')

    def __init__(self, params, M: Mode, flip: bool) -> None:
        self.params, self.M, self.flip = params, M, flip
        self.single = hasattr(params, 'FNOMIN')     # one TireParams (else one per row)
        P0 = params if self.single else params[0]
        self.vx0, self.p0 = P0.LONGVL, P0.INFLPRES
        self.vx1 = _readonly(np.full(1, float(self.vx0)))
        self.p1 = _readonly(np.full(1, float(self.p0)))
        self.flags = (1 if flip else 0) | (4 if M.limits else 0)
        self.flags2 = self.flags | 2
        self.fronts: dict[bool, Any] = {}
        self.pa = None
        self.run0 = self.run1 = None

    def load_front(self, omega_given: bool):
        """Return the compiled front module of this plan (loaded once, then cached)."""
        from pac2002_ros.model import front

        mod = self.fronts.get(omega_given)
        if mod is None:
            self.pa = kernels.pack(self.params)     # before the module: another thread may
            mod = front.load(self.params, self.M, omega_given)              # read both
            self.fronts[omega_given] = mod
            if omega_given:
                self.run1 = mod.front
            else:
                self.run0 = mod.front
        return mod

    def runner(self, omega_given: bool, n: int):
        """Return the front for ``n`` rows: ``front``, or ``front_par`` for a long batch."""
        mod = self.load_front(omega_given)
        return mod.front if n < kernels.PARALLEL_N else _parallel(self, mod)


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


def _inst_kya_q(F0: float, F1: float, a0: float, a1: float, K0: float) -> float:
    """E122 between two consecutive rows: dFy/dalpha, or Kya where the quotient is not finite.

    Plain floats: the small-N path calls it from Python, the compiled front end compiles it
    (front.py).  x/0 (±Inf or NaN in MFeval) is not finite either.
    """
    d = a1 - a0
    q = (F1 - F0) / d if d != 0.0 else math.inf
    return q if q - q == 0.0 else K0                                    # finite test


_FY, _ALPHA_P, _KYA, _MUY, _INSTKYA = (_S[n] for n in ('Fy', 'alpha_p', 'Kya', 'muy',
                                                        'instKya'))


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
    if fast and n:                          # the compiled front on the columns as they are
        c = x.T
        p = c[6] if k > 6 and c[6].sum() != 0.0 else None              # §3.1 column-sum rule
        omega_given = k == 8 and bool(c[7].sum() != 0.0)
        run = plan.runner(omega_given, n)
        out = np.empty((_NCOL, n))
        rc = run(c[0], c[1], c[2], c[3], c[4], c[5], p, c[7] if omega_given else None,
                 plan.pa, out, plan.flags2)
        if rc == 0:
            return out[:30].T
    cols = np.empty((8, n))
    for s in range(0, n, CHUNK):            # x transposed in cache-sized blocks (2.5x faster)
        cols[:k, s:s + CHUNK] = x[s:s + CHUNK].T
    if k < 7 or cols[6].sum() == 0.0:                                   # §3.1 column-sum rule
        cols[6] = plan.p0
    if k < 8:
        cols[7] = 0.0                       # omega not given
    omega_given = k == 8 and cols[7].sum() != 0.0
    if fast:                                # a NaN or Inf (raises, naming it) or no rows
        return _front_columns(plan, cols, omega_given, True)[:30].T
    _check_finite(cols)
    return _finish(plan, cols, omega_given, True).T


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
