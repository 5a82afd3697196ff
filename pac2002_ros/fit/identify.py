"""Parameter identification driver: the stages of `stages.STAGES`, one least-squares each.

Procedure (seed §3.2):

1. Start values: the template's coefficients (``start='template'``) or the generic set of
   `generic.py` (``start='generic'``). The template always supplies what is not fitted.
2. Ranges: the fitting copy gets FZMIN/FZMAX, KPUMIN/KPUMAX, ALPMIN/ALPMAX, CAMMIN/CAMMAX
   widened to enclose the data, so mode 111 (limit checks on: E <= 1 clamps as in use) never
   saturates a measured input. The fitted file keeps these widened ranges (a fitted model is
   valid where it was measured); the report lists every change.
3. Stages in seed order; each fits only the coefficients its rows can identify
   (`stages.select`) and is skipped, with a message, when its rows or channels are missing.
   The pure force stages first match the model's own friction (mux, muy) and slip-stiffness
   (Kxk, Kya) outputs to the peaks and slopes read off the sweeps (a seed pass). Then a core
   pass over the dominant coefficients, from the current values and from the stage's start
   grid (`Stage.starts`, secondary coefficients at their generic values), and a pass over
   all coefficients from the best core result; each pass is a
   `scipy.optimize.least_squares` (trf, x_scale='jac', bounds of `stages.py`) and the lowest
   cost wins. A robust loss (soft_l1, huber) is used in the final pass with f_scale = 2 x the
   robust spread (1.4826 MAD) of the scaled residuals at its start. The refine stage then
   alternates the aligning and combined stages, which are coupled through s*Fx (E102).
4. Ctrl-C (KeyboardInterrupt) stops the fit, keeps the best point of the running pass and
   returns with ``interrupted=True``; the caller still writes the file.
"""

from collections.abc import Callable
import dataclasses
import logging
import math
import time
from typing import Any

import numpy as np

from pac2002_ros.errors import FitError
from pac2002_ros.fit.data import KAPPA_FREE, Measurements, masks, peak_and_slope
from pac2002_ros.fit.generic import generic_start, generic_values
from pac2002_ros.fit.program import PROGRAMS, coverage
from pac2002_ros.fit.residuals import FIT_MODE, Residuals, widen_ranges
from pac2002_ros.fit.stages import (
    REFINE_GAIN,
    REFINE_ROUNDS,
    REFINED,
    STAGE_BY_NAME,
    STAGES,
    Coef,
    Stage,
    features,
    select,
    stage_rows,
)

logger = logging.getLogger(__name__)

LOSSES = ('linear', 'soft_l1', 'huber')
STARTS = ('template', 'generic')
SCIPY_HINT = "fitting needs scipy: pip install 'pac2002_ros[fit]' (or pip install scipy)"

Progress = Callable[[str], None]


@dataclasses.dataclass(frozen=True)
class StageResult:
    """Outcome of one stage.

    Attributes
    ----------
    name, title : str
        Stage name and description.
    status : str
        'fitted', 'skipped' or 'interrupted'.
    message : str
        Why it was skipped, or the optimiser's final message.
    fitted : tuple of str
        Coefficients fitted.
    kept : tuple of str
        Coefficients kept at their start value, each with the reason.
    rows : int
        Rows used.
    nfev : int
        Residual evaluations (all passes, Jacobian included).
    rms_start, rms_end : dict of str to float
        RMS error per channel [N, N m] before and after the stage.
    seconds : float
        Wall time [s].
    """

    name: str
    title: str
    status: str
    message: str
    fitted: tuple[str, ...] = ()
    kept: tuple[str, ...] = ()
    rows: int = 0
    nfev: int = 0
    rms_start: dict[str, float] = dataclasses.field(default_factory=dict)
    rms_end: dict[str, float] = dataclasses.field(default_factory=dict)
    seconds: float = 0.0


@dataclasses.dataclass(frozen=True)
class FitResult:
    """Outcome of `fit`.

    Attributes
    ----------
    params : TireParams
        Fitted parameters (template + fitted coefficients + widened ranges).
    start : TireParams
        Start parameters (template or generic), with the widened ranges.
    stages : tuple of StageResult
        One per stage of `stages.STAGES`, in order.
    interrupted : bool
        True when Ctrl-C stopped the fit; `params` is then the best point reached.
    messages : tuple of str
        Coverage against the program, range changes and other notes.
    seconds : float
        Total wall time [s].
    """

    params: Any
    start: Any
    stages: tuple[StageResult, ...]
    interrupted: bool
    messages: tuple[str, ...]
    seconds: float


# [R] below: pinned by test_large_stage_is_subsampled
MAX_ROWS = 4000   # a stage with more rows is fitted on an even subsample (RMS: all rows) [R]


def _least_squares() -> Callable[..., Any]:
    try:
        from scipy.optimize import least_squares
    except ImportError:
        raise FitError(SCIPY_HINT) from None
    return least_squares


def check_signs(data: Measurements) -> None:
    """Refuse data whose slip stiffnesses have the wrong sign for ISO-W.

    Parameters
    ----------
    data : Measurements
        The measurements.

    Raises
    ------
    FitError
        When Fx falls with kappa or Fy rises with alpha near zero slip (SAE or mirrored data).
    """
    mk = masks(data)
    for chan, rows, x, limit, expect in (
            ('Fx', mk['longitudinal'], data.kappa, 0.03, +1.0),
            ('Fy', mk['lateral'], data.alpha, math.radians(2.0), -1.0)):
        if chan not in data.channels:
            continue
        y = data.channels[chan]
        sel = rows & (np.abs(x) <= limit) & np.isfinite(y)
        if np.count_nonzero(sel) < 3 or np.ptp(x[sel]) <= 0.0:
            continue
        slope = np.polyfit(x[sel], y[sel], 1)[0]
        if slope * expect < 0.0:
            var = 'kappa' if chan == 'Fx' else 'alpha'
            raise FitError(
                f'{data.source}: {chan} {"falls" if expect > 0 else "rises"} with {var} near '
                f'zero slip ({slope:.4g} per unit); the data are not in ISO-W axes (ISO-W: '
                'Fx > 0 when driving, Fy < 0 for alpha > 0). Convert them (SAE -> ISO-W: '
                'negate alpha and Fy, Mz, ...) before fitting')


def check_units(data: Measurements) -> None:
    """Refuse inputs that look like degrees or percent instead of radians and fractions.

    Parameters
    ----------
    data : Measurements
        The measurements.

    Raises
    ------
    FitError
        |alpha| > pi/2, |gamma| > 0.5 rad (29 deg) or |kappa| > 3 somewhere.
    """
    for col, limit, hint in (('alpha', math.pi / 2, 'radians (degrees given?)'),
                             ('gamma', 0.5, 'radians (degrees given?)'),
                             ('kappa', 3.0, 'a fraction, -1 = locked wheel (percent given?)')):
        v = float(np.max(np.abs(getattr(data, col))))
        if v > limit:
            raise FitError(f'{data.source}: |{col}| reaches {v:.4g}; {col} must be in {hint}')


def _seed(stage: Stage, fitted: tuple[str, ...], params: Any, data: Measurements,
          least_squares: Callable[..., Any]) -> Any:
    """Match the model's mux/muy and Kxk/Kya outputs to the peaks and slopes of the data."""
    which = 'longitudinal' if stage.name == 'longitudinal' else 'lateral'
    t = peak_and_slope(data, which)
    if t is None:
        return params
    from pac2002_ros.model.steady_state import evaluate

    x_ = 'X' if stage.name == 'longitudinal' else 'Y'
    mu_names = [n for n in (f'PD{x_}1', f'PD{x_}2') if n in fitted]
    k_names = [n for n in ((f'PK{x_}1', f'PK{x_}2', f'PK{x_}3') if x_ == 'X' else
                           ('PKY1', 'PKY2')) if n in fitted][:t['Fz'].size]
    n = t['Fz'].size
    zero = np.zeros(n)
    coefs = {c.name: c for c in stage.coefs}
    for names, col, target in ((mu_names[:n], 'mux' if x_ == 'X' else 'muy', t['mu']),
                               (k_names, 'Kxk' if x_ == 'X' else 'Kya', t['K'])):
        if not names:
            continue
        scale = float(np.max(np.abs(target))) or 1.0

        def r(x: np.ndarray, names: list[str] = names, col: str = col,
              target: np.ndarray = target, scale: float = scale,
              params: Any = params) -> np.ndarray:
            p = dataclasses.replace(params, **dict(zip(names, map(float, x), strict=True)))
            with np.errstate(all='ignore'):
                out = evaluate(p, t['Fz'], zero, zero, zero, 0.0, np.full(n, p.LONGVL),
                               mode=FIT_MODE)
            v = (np.abs(getattr(out, col)) if col.startswith('mu') else getattr(out, col))
            res = (v - target) / scale
            return np.where(np.isfinite(res), res, 1e2)

        x0 = _clip_start([getattr(params, nm) for nm in names], [coefs[nm] for nm in names])
        lo, hi = zip(*((coefs[nm].lo, coefs[nm].hi) for nm in names), strict=True)
        sol = least_squares(r, x0, bounds=(lo, hi), x_scale='jac', method='trf', max_nfev=200)
        params = dataclasses.replace(params, **dict(zip(names, map(float, sol.x), strict=True)))
    return params


def _clip_start(x0: list[float], coefs: list[Any]) -> np.ndarray:
    """Start vector strictly inside the bounds (least_squares requires it)."""
    x = np.array(x0, dtype=float)
    for i, c in enumerate(coefs):
        lo, hi = c.lo, c.hi
        span = (hi - lo) if math.isfinite(hi - lo) else max(1.0, abs(x[i]))
        if x[i] <= lo:
            x[i] = lo + 1e-3 * span if math.isfinite(lo) else x[i]
        if x[i] >= hi:
            x[i] = hi - 1e-3 * span if math.isfinite(hi) else x[i]
    return x


def _mad_scale(r: np.ndarray) -> float:
    med = np.median(r)
    return max(2.0 * 1.4826 * float(np.median(np.abs(r - med))), 1e-4)


def _run_stage(stage: Stage, params: Any, data: Measurements, *, seed: bool, loss: str,
               max_nfev: int, least_squares: Callable[..., Any], max_rows: int = MAX_ROWS,
               progress: Progress | None,
               only: tuple[Coef, ...] | None = None) -> tuple[Any, StageResult, bool]:
    """Fit one stage (or exactly the coefficients `only`); returns (params, result, stop)."""
    t0 = time.monotonic()
    present = [c for c in stage.channels if c in data.channels]
    if not present:
        return params, StageResult(stage.name, stage.title, 'skipped',
                                   f'no {"/".join(stage.channels)} column in the data'), False
    if stage.needs_rows and not masks(data)[stage.needs_rows].any():
        why = {'lon_sweep': 'no pure longitudinal slip rows (|alpha| <= 0.25 deg, |kappa| > '
                            f'{KAPPA_FREE:g})',
               'lat_sweep': f'no pure lateral slip rows (free rolling, |kappa| <= {KAPPA_FREE:g}'
                            ', |alpha| > 0.25 deg)',
               'combined': 'no combined-slip rows (|alpha| > 0.25 deg with |kappa| > '
                           f'{KAPPA_FREE:g})'}[stage.needs_rows]
        return params, StageResult(stage.name, stage.title, 'skipped',
                                   f'{why}; its coefficients are kept from the start'), False
    rows = stage_rows(stage, data)
    note = ''
    if rows.sum() > max_rows:                       # even subsample keeps every sweep
        step = math.ceil(rows.sum() / max_rows)
        keep = np.zeros(len(data), dtype=bool)
        keep[np.flatnonzero(rows)[::step]] = True
        note = f'fitted on 1 in {step} of {int(rows.sum())} rows; '
        full_rows, rows = rows, keep
    else:
        full_rows = rows
    sub = data.subset(rows)
    if only is None:
        coefs, kept = select(stage, features(stage, data))
    else:
        coefs, kept = only, ()
    if not coefs:
        return params, StageResult(stage.name, stage.title, 'skipped',
                                   'no coefficient is identifiable from these rows'), False
    names = tuple(c.name for c in coefs)
    res = Residuals(params, names, sub, present)
    if res.size < 2 * max(1, len(names)):
        return params, StageResult(stage.name, stage.title, 'skipped',
                                   f'{res.size} measured values cannot identify {len(names)} '
                                   'coefficients', (), tuple(c.name for c in stage.coefs),
                                   int(rows.sum())), False
    rms0 = (res if full_rows is rows else
            Residuals(params, names, data.subset(full_rows), present)).rms(params)
    interrupted = False
    nfev = 0
    message = ''
    lo_hi = {c.name: (c.lo, c.hi) for c in coefs}

    def run_pass(pname: str, pc: tuple[Coef, ...], starts: list[Any],
                 robust: bool) -> tuple[Any, str, int, bool, int]:
        """Least squares from each start: (best params, message, evals, stopped, winner)."""
        pn = tuple(c.name for c in pc)
        lo, hi = zip(*(lo_hi[n] for n in pn), strict=True)
        best, message, evals, winner = (math.inf, starts[0]), '', 0, 0
        for j, p_start in enumerate(starts):
            label = pname if len(starts) == 1 else f'{pname} start {j + 1}/{len(starts)}'
            res = Residuals(p_start, pn, sub, present, progress=None
                            if progress is None else (lambda ev, cost, b, label=label: progress(
                                f'  {stage.name} [{label}] eval {ev}: cost {cost:.4g} '
                                f'(best {b:.4g})')))
            x0 = _clip_start([getattr(p_start, n) for n in pn], list(pc))
            kw = {'loss': loss, 'f_scale': _mad_scale(res(x0))} if robust else {}
            try:
                sol = least_squares(res, x0, bounds=(lo, hi), x_scale='jac', method='trf',
                                    max_nfev=max_nfev, **kw)
                x, msg, stop = sol.x, str(sol.message), False
            except KeyboardInterrupt:
                x = res.best_x if res.best_x is not None else x0
                msg, stop = 'interrupted (Ctrl-C): best point so far kept', True
            evals += res.evals
            cost = 0.5 * float(np.sum(res.residual_of(res.params(x)) ** 2))
            if cost < best[0]:
                best, message, winner = (cost, res.params(x)), msg, j
            if stop:
                return best[1], msg, evals, True, winner
        return best[1], message, evals, False, winner

    try:
        if seed and stage.name in ('longitudinal', 'lateral'):
            params = _seed(stage, names, params, data, least_squares)
        core = tuple(c for c in coefs if c.core)
        passes = ([('core', core)] if 0 < len(core) < len(coefs) else []) + [('all', coefs)]
        gv = generic_values(params)
        neutral = {c.name: gv[c.name] for c in coefs
                   if not c.core and c.name in gv and c.name not in REFINED}
        incoming_won = True
        for k, (pname, pc) in enumerate(passes):
            starts = [params]
            if k == 0 and only is None:         # start grid, secondary terms generic
                pn = {c.name for c in pc}
                starts += [dataclasses.replace(params, **neutral, **dict(alt))
                           for alt in stage.starts if all(n in pn for n, _ in alt)]
            elif k > 0 and incoming_won and only is None and neutral and any(
                    getattr(params, n) != v for n, v in neutral.items()):
                # the start's own secondary terms (a template of another tire) survived
                # the core pass: also try them at their generic values
                starts.append(dataclasses.replace(params, **neutral))
            params, message, ev, interrupted, winner = run_pass(
                pname, pc, starts, loss != 'linear' and k == len(passes) - 1)
            incoming_won = k == 0 and winner == 0
            nfev += ev
            if interrupted:
                break
    except KeyboardInterrupt:
        interrupted, message = True, 'interrupted (Ctrl-C) while seeding'
    final = Residuals(params, names, data.subset(full_rows), present)
    return params, StageResult(
        stage.name, stage.title, 'interrupted' if interrupted else 'fitted', note + message,
        names, kept, int(full_rows.sum()), nfev, rms0, final.rms(params),
        time.monotonic() - t0), interrupted


def _total_cost(params: Any, data: Measurements) -> float:
    """Cost over all rows and force/moment channels (each scaled by its peak)."""
    r = Residuals(params, (), data, ('Fx', 'Fy', 'Mz')).residual_of(params)
    return 0.5 * float(r @ r)


def _refine(stage: Stage, params: Any, data: Measurements, results: list[StageResult],
            progress: Progress | None, **kw: Any) -> tuple[Any, StageResult, bool]:
    """Alternate the aligning and combined stages (their fitted coefficients only)."""
    done = {r.name: r for r in results if r.status == 'fitted'}
    if 'aligning' not in done or 'combined' not in done:
        return params, StageResult(stage.name, stage.title, 'skipped',
                                   'needs both the aligning and the combined stage'), False
    t0 = time.monotonic()
    table = {c.name: c for s in STAGES for c in s.coefs}
    blocks = [(STAGE_BY_NAME[n], tuple(dataclasses.replace(table[c], core=False)
                                       for c in done[n].fitted)) for n in ('aligning',
                                                                         'combined')]
    names = tuple(dict.fromkeys(c.name for _, cs in blocks for c in cs))
    rms0 = Residuals(params, (), data, stage.channels).rms(params)
    best, cost = params, _total_cost(params, data)
    nfev, rounds, stop = 0, 0, False
    for k in range(REFINE_ROUNDS):
        for st, only in blocks:
            params, r, stop = _run_stage(st, params, data, only=only, progress=progress, **kw)
            nfev += r.nfev
            if stop:
                break
        new = _total_cost(params, data)
        rounds = k + 1
        if new < cost:
            best, gain, cost = params, (cost - new) / cost, new
        else:
            gain = 0.0
        if progress is not None:
            progress(f'  refine round {rounds}: total cost {new:.5g} ({100 * gain:.1f} % lower)')
        if stop or gain < REFINE_GAIN:
            break
    res = StageResult(stage.name, stage.title, 'interrupted' if stop else 'fitted',
                      f'{rounds} round(s) of aligning + combined', names, (), len(data), nfev,
                      rms0, Residuals(best, (), data, stage.channels).rms(best),
                      time.monotonic() - t0)
    return best, res, stop


def fit(data: Measurements, template: Any, *, start: str = 'template',
        generic: str = 'auto', program: str = 'reduced', loss: str = 'linear',
        stages: tuple[str, ...] | None = None, max_nfev: int = 200,
        max_rows: int = MAX_ROWS, progress: Progress | None = None) -> FitResult:
    """Identify PAC2002 coefficients from measurements (seed §3.2).

    Parameters
    ----------
    data : Measurements
        The measurements (see `data.read_measurements`).
    template : TireParams
        Supplies everything not fitted (dimensions, FNOMIN, vertical data, ranges) and, with
        ``start='template'``, the start coefficients.
    start : str, optional
        'template' or 'generic' (`generic.generic_start`).
    generic : str, optional
        Generic set for ``start='generic'``: 'auto' (by FNOMIN), 'car' or 'truck'.
    program : str, optional
        'reduced' (seed Table 2) or 'full' (Table 1): the data are checked against it and
        the missing conditions reported.
    loss : str, optional
        'linear', 'soft_l1' or 'huber' (least_squares loss of the final pass).
    stages : tuple of str or None, optional
        Names of the stages to run (default: all, in order).
    max_nfev : int, optional
        Iteration limit of each least-squares pass.
    max_rows : int, optional
        A stage with more rows is fitted on an even subsample of about this many rows (the
        RMS values are still computed on all of them).
    progress : callable or None, optional
        Receives one text line per stage event and about one per second while iterating.

    Returns
    -------
    FitResult
        Fitted parameters, per-stage results, messages.

    Raises
    ------
    FitError
        scipy missing, bad option, data not in ISO-W, or no stage could run.
    """
    least_squares = _least_squares()
    if start not in STARTS:
        raise FitError(f'start must be one of {", ".join(STARTS)}, got {start!r}')
    if loss not in LOSSES:
        raise FitError(f'loss must be one of {", ".join(LOSSES)}, got {loss!r}')
    if program not in PROGRAMS:
        raise FitError(f'program must be one of {", ".join(PROGRAMS)}, got {program!r}')
    t0 = time.monotonic()
    check_units(data)
    check_signs(data)
    say = progress or (lambda _line: None)
    FNOMIN = float(template.FNOMIN)
    messages = [f'program {program}: {m}' for m in coverage(program, data, FNOMIN)]
    ratio = float(np.median(data.Fz)) / FNOMIN
    if not 0.3 <= ratio <= 3.0:
        messages.insert(0, f'WARNING: the median measured load is {ratio:.3g} x the template '
                        f'FNOMIN ({FNOMIN:g} N); the coefficients are relative to FNOMIN, so '
                        'use a template of this tire size')
    p0 = generic_start(template, generic) if start == 'generic' else template
    p0, widened = widen_ranges(p0, data)
    messages += widened
    params = p0
    results, interrupted = [], False
    wanted = tuple(s.name for s in STAGES) if stages is None else stages
    for i, stage in enumerate(STAGES):
        if stage.name not in wanted or interrupted:
            why = 'not requested' if stage.name not in wanted else 'fit interrupted'
            results.append(StageResult(stage.name, stage.title, 'skipped', why))
            continue
        say(f'stage {i + 1}/{len(STAGES)} {stage.name}: {stage.title}')
        kw = {'loss': loss, 'max_nfev': max_nfev, 'least_squares': least_squares,
              'max_rows': max_rows}
        try:
            if stage.name == 'refine':
                params, r, interrupted = _refine(stage, params, data, results, progress,
                                                 seed=False, **kw)
            else:
                params, r, interrupted = _run_stage(stage, params, data, progress=progress,
                                                    seed=True, **kw)
        except KeyboardInterrupt:
            interrupted = True
            r = StageResult(stage.name, stage.title, 'interrupted',
                            'interrupted (Ctrl-C) between passes: earlier stages kept')
        results.append(r)
        if r.status == 'skipped':
            say(f'  skipped: {r.message}')
        else:
            rms = ', '.join(f'{c} {v:.4g}' for c, v in r.rms_end.items())
            say(f'  {r.status}: {len(r.fitted)} coefficients, {r.nfev} evaluations, '
                f'{r.seconds:.1f} s; RMS {rms}')
    if not any(r.status != 'skipped' for r in results):
        raise FitError(f'{data.source}: no stage could be fitted: ' + '; '.join(
            f'{r.name}: {r.message}' for r in results))
    return FitResult(params, p0, tuple(results), interrupted, tuple(messages),
                     time.monotonic() - t0)
