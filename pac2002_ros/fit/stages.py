"""The identification stages as data: order, rows, channels, coefficients, bounds (seed §3.2).

Order per seed §3.2: pure longitudinal and pure lateral first, then the pure aligning moment,
then combined slip; overturning and rolling-resistance moments last (they use the fitted
forces). Each coefficient names the data features it needs (`FEATURES`); a coefficient whose
features are absent is not fitted and keeps its start value (template or generic).

Bounds only where physics or the ISO-W sign convention demands it [R]:

* shape factors C in [1, 2] for the forces (a peak exists; the sliding force keeps its sign),
  [0.8, 2.5] for the trail (QCZ1), [0.3, 2] for the combined weighting functions;
* peak friction PDX1, PDY1 in [0.05, 4] (> 0; the sign of Fy lives in PKY1), peak trail
  QDZ1 > 0, slip stiffness PKX1 > 0, cornering stiffness PKY1 < 0 (ISO-W), PKY2 > 0;
* curvature at nominal load PEX1, PEY1, QEZ1, REX1, REY1 <= 1 (spec E39, E52, E65, E81, E90);
* trail and residual slopes QBZ1 > 0, QBZ9 >= 0, combined slopes RBX1, RBY1 >= 0;
  rolling resistance QSY1 >= 0.

[R] pinned by test_physical_sign_bounds.
"""

import dataclasses
import math

import numpy as np
import numpy.typing as npt

from pac2002_ros.fit.data import (
    ALPHA_GAP,
    ALPHA_ZERO,
    GAMMA_GAP,
    Measurements,
    levels,
    load_gap,
    masks,
)

INF = math.inf

FEATURES = {
    'loads2': 'at least 2 load levels',
    'loads3': 'at least 3 load levels',
    'camber': 'at least 2 inclination levels spanning >= 1 deg',
    'peak': 'slip beyond the force peak (|kappa| >= 0.1 or |alpha| >= 6 deg)',
    'both_signs': 'slip of both signs beyond the linear range',
    'both_alpha': 'kappa sweeps at slip angles of both signs',
    'both_kappa': 'kappa sweeps with driving and braking slip',
    'alpha_levels2': 'kappa sweeps at >= 2 non-zero slip angles',
    'speeds2': 'at least 2 speed levels',
    'speeds3': 'at least 3 speed levels',
    'fx_varies': 'rows with a driving or braking force',
    'fy_varies': 'rows with a lateral force',
}


@dataclasses.dataclass(frozen=True)
class Coef:
    """One coefficient a stage may fit.

    Attributes
    ----------
    name : str
        Verbatim .tir name.
    lo, hi : float
        Bounds (-inf / inf when free).
    needs : tuple of str
        Data features (keys of `FEATURES`) required to identify it.
    core : bool
        Fitted in the first (core) pass, which settles the dominant shape before the shifts
        and secondary dependencies are freed.
    """

    name: str
    lo: float = -INF
    hi: float = INF
    needs: tuple[str, ...] = ()
    core: bool = False


@dataclasses.dataclass(frozen=True)
class Stage:
    """One least-squares problem of the identification.

    Attributes
    ----------
    name : str
        Short name ('longitudinal', 'lateral', 'aligning', 'combined', 'overturning',
        'rolling').
    title : str
        Description for messages.
    rows : str
        Row set of `data.masks` the stage fits.
    channels : tuple of str
        Measured channels in the residual.
    coefs : tuple of Coef
        Candidate coefficients.
    needs_rows : str
        Row set that must be non-empty for the stage to run; the data features are read
        from these rows (the ones that carry the stage's slip), '' = `rows`.
    starts : tuple
        Alternative start values ((name, value), ...) of the core pass, tried besides the
        current values (with the stage's secondary coefficients at their generic values);
        the lowest cost wins. Shape C and curvature E trade off against each other and the
        cost has local minima in (C, E); likewise the combined slopes RBX1, RBY1 [R].

    [R] exercised by test_full_program_prediction.
    """

    name: str
    title: str
    rows: str
    channels: tuple[str, ...]
    coefs: tuple[Coef, ...]
    needs_rows: str = ''
    starts: tuple[tuple[tuple[str, float], ...], ...] = ()


def grid(c_name: str, e_name: str, cs: tuple[float, ...] = (1.2, 1.5, 1.8),
         es: tuple[float, ...] = (-3.0, 0.0, 0.6)) -> tuple[tuple[tuple[str, float], ...], ...]:
    """Alternative core-pass starts: every (C, E) pair of the two grids [R].

    [R] exercised by test_full_program_prediction.
    """
    return tuple(((c_name, c), (e_name, e)) for c in cs for e in es)


def C(name: str, lo: float = -INF, hi: float = INF, *needs: str,  # noqa: N802 (table)
      core: bool = False) -> Coef:
    """Shorthand constructor of a `Coef`."""
    return Coef(name, lo, hi, tuple(needs), core)


LONGITUDINAL = Stage(
    'longitudinal', 'pure longitudinal force Fx0 (spec §3.6)', 'longitudinal', ('Fx',), (
        C('PCX1', 1.0, 2.0, 'peak', core=True),          # E32
        C('PDX1', 0.05, 4.0, 'peak', core=True),         # E33
        C('PDX2', -INF, INF, 'peak', 'loads2', core=True),
        C('PDX3', -INF, INF, 'peak', 'camber'),
        C('PEX1', -INF, 1.0, 'peak', core=True),         # E39, Ex <= 1
        C('PEX2', -INF, INF, 'peak', 'loads2'),
        C('PEX3', -INF, INF, 'peak', 'loads3'),
        C('PEX4', -INF, INF, 'peak', 'both_signs'),
        C('PKX1', 1e-3, INF, core=True),                 # E35, Kxk > 0
        C('PKX2', -INF, INF, 'loads2', core=True),
        C('PKX3', -INF, INF, 'loads3'),
        C('PHX1'),                                       # E37
        C('PHX2', -INF, INF, 'loads2'),
        C('PVX1', -INF, INF, 'both_signs'),              # with one-sided kappa SVx and
        C('PVX2', -INF, INF, 'both_signs', 'loads2'),    # SHx are collinear: keep SVx
    ), needs_rows='lon_sweep',
    starts=grid('PCX1', 'PEX1'))

LATERAL = Stage(
    'lateral', 'pure lateral force Fy0 (spec §3.7)', 'lateral', ('Fy',), (
        C('PCY1', 1.0, 2.0, 'peak', core=True),          # E49
        C('PDY1', 0.05, 4.0, 'peak', core=True),         # E50
        C('PDY2', -INF, INF, 'peak', 'loads2', core=True),
        C('PDY3', -INF, INF, 'peak', 'camber'),
        C('PEY1', -INF, 1.0, 'peak', core=True),         # E52, Ey <= 1
        C('PEY2', -INF, INF, 'peak', 'loads2'),
        C('PEY3', -INF, INF, 'peak', 'both_signs'),
        C('PEY4', -INF, INF, 'peak', 'both_signs', 'camber'),
        C('PKY1', -INF, -1e-3, core=True),               # E44, ISO-W: Kya < 0
        C('PKY2', 0.05, INF, 'loads2', core=True),
        C('PKY3', -INF, INF, 'camber'),
        C('PHY1'),                                       # E46
        C('PHY2', -INF, INF, 'loads2'),
        C('PHY3', -INF, INF, 'camber'),
        C('PVY1'),                                       # E45, E47
        C('PVY2', -INF, INF, 'loads2'),
        C('PVY3', -INF, INF, 'camber'),
        C('PVY4', -INF, INF, 'camber', 'loads2'),
    ), needs_rows='lat_sweep',
    starts=grid('PCY1', 'PEY1'))

ALIGNING = Stage(
    'aligning', 'pure aligning moment Mz0 (spec §3.8)', 'lateral', ('Mz',), (
        C('QBZ1', 1e-3, INF, core=True),                 # E63, Bt > 0
        C('QBZ2', -INF, INF, 'loads2'),
        C('QBZ3', -INF, INF, 'loads3'),
        C('QBZ4', -INF, INF, 'camber'),
        C('QBZ5', -INF, INF, 'camber'),
        C('QBZ9', 0.0, INF, core=True),                  # E76
        C('QCZ1', 0.8, 2.5, 'peak', core=True),          # E64
        C('QDZ1', 1e-4, INF, core=True),                 # E62, peak trail > 0
        C('QDZ2', -INF, INF, 'loads2', core=True),
        C('QDZ3', -INF, INF, 'camber'),
        C('QDZ4', -INF, INF, 'camber'),
        C('QDZ6', core=True),                            # E75
        C('QDZ7', -INF, INF, 'loads2'),
        C('QDZ8', -INF, INF, 'camber'),
        C('QDZ9', -INF, INF, 'camber', 'loads2'),
        C('QEZ1', -INF, 1.0, 'peak', core=True),         # E65, Et <= 1
        C('QEZ2', -INF, INF, 'peak', 'loads2'),
        C('QEZ3', -INF, INF, 'peak', 'loads3'),
        C('QEZ4', -INF, INF, 'peak', 'both_signs'),
        C('QEZ5', -INF, INF, 'peak', 'both_signs', 'camber'),
        C('QHZ1'),                                       # E57
        C('QHZ2', -INF, INF, 'loads2'),
        C('QHZ3', -INF, INF, 'camber'),
        C('QHZ4', -INF, INF, 'camber', 'loads2'),
    ), needs_rows='lat_sweep',
    starts=grid('QCZ1', 'QEZ1', (1.0, 1.4, 1.8)))

COMBINED = Stage(
    'combined', 'combined slip Fx, Fy, Mz (spec §3.10-3.12)', 'all', ('Fx', 'Fy', 'Mz'), (
        C('RBX1', 0.0, INF, core=True),                  # E83
        C('RBX2', -INF, INF, 'peak'),
        C('RBX3', -INF, INF, 'camber'),
        C('RCX1', 0.3, 2.0, core=True),                  # E80
        C('REX1', -INF, 1.0),                            # E81, Exa <= 1
        C('REX2', -INF, INF, 'loads2'),
        C('RHX1', -INF, INF, 'both_alpha'),              # E82: alpha shift
        C('RBY1', 0.0, INF, core=True),                  # E92
        C('RBY2', -INF, INF, 'alpha_levels2'),
        C('RBY3', -INF, INF, 'both_alpha', 'alpha_levels2'),
        C('RBY4', -INF, INF, 'camber'),
        C('RCY1', 0.3, 2.0, core=True),                  # E91
        C('REY1', -INF, 1.0),                            # E90, Eyk <= 1
        C('REY2', -INF, INF, 'loads2'),
        C('RHY1', -INF, INF, 'peak'),                    # E89: kappa shift; its load
        # [R] below: pinned by test_reduced_program_identifiability
        C('RHY2', -INF, INF, 'both_kappa', 'loads2'),    # term needs both kappa signs [R]
        C('RVY1', core=True),                            # E87
        C('RVY2', -INF, INF, 'loads2'),
        C('RVY3', -INF, INF, 'camber'),
        C('RVY4', -INF, INF, 'alpha_levels2'),
        C('RVY5'),                                       # E88
        C('RVY6'),
        C('SSZ1', core=True),                            # E98
        C('SSZ2', -INF, INF, 'fy_varies'),
        C('SSZ3', -INF, INF, 'camber'),
        C('SSZ4', -INF, INF, 'camber', 'loads2'),
        C('QBZ9', 0.0, INF),      # refined: Mzr = Dr cos(atan(Br alpha_r,eq)) decays with
    ), needs_rows='combined',     # kappa (E97, E98), which pure lateral data hardly show
    starts=tuple((('RBX1', bx), ('RBY1', by)) for bx in (6.0, 15.0) for by in (4.0, 12.0)))

OVERTURNING = Stage(
    'overturning', 'overturning moment Mx (spec §3.13)', 'all', ('Mx',), (
        C('QSX1', core=True),                            # E105
        C('QSX2', -INF, INF, 'camber', core=True),
        C('QSX3', -INF, INF, 'fy_varies', core=True),
    ))

ROLLING = Stage(
    'rolling', 'rolling-resistance moment My (spec §3.14)', 'all', ('My',), (
        C('QSY1', 0.0, INF, core=True),                  # E107
        C('QSY2', -INF, INF, 'fx_varies', core=True),
        C('QSY3', -INF, INF, 'speeds2', core=True),
        C('QSY4', -INF, INF, 'speeds3', core=True),
    ))

REFINE = Stage(
    'refine', 'aligning and combined stages again, until the total cost settles', 'all',
    ('Fx', 'Fy', 'Mz'), ())
# Mz of the pure lateral sweeps contains s*Fx with the free-rolling Fx (E102), i.e. combined
# coefficients (SSZ*, RBX*, QBZ9) fitted after the aligning stage; alternating the two stages
# (block coordinate descent) removes that coupling at a fraction of a joint fit's cost [R].
# ... [R] exercised by test_rms_on_fitted_data_within_noise
REFINE_ROUNDS = 3          # at most this many (aligning, combined) rounds
REFINE_GAIN = 0.02         # stop when a round lowers the total cost by less than 2 %

REFINED = frozenset({'QBZ9'})     # fitted again by a later stage that identifies it better

STAGES: tuple[Stage, ...] = (LONGITUDINAL, LATERAL, ALIGNING, COMBINED, REFINE, OVERTURNING,
                             ROLLING)
STAGE_BY_NAME = {s.name: s for s in STAGES}


def _count_levels(values: npt.NDArray[np.float64], gap: float) -> int:
    return int(levels(values, gap)[0].size)


def features(stage: Stage, data: Measurements) -> frozenset[str]:
    """Find the data features present in the rows of `stage` (keys of `FEATURES`).

    Parameters
    ----------
    stage : Stage
        The stage.
    data : Measurements
        All measurements.

    Returns
    -------
    frozenset of str
        The features found.
    """
    mk = masks(data)
    sel = mk[stage.needs_rows or stage.rows] & _channel_rows(stage, data)
    if not sel.any():
        return frozenset()
    f = set()
    nload = _count_levels(data.Fz[sel], load_gap(data.Fz))
    if nload >= 2:
        f.add('loads2')
    if nload >= 3:
        f.add('loads3')
    g = data.gamma[sel]
    if _count_levels(g, GAMMA_GAP) >= 2 and np.ptp(g) >= math.radians(1.0):
        f.add('camber')
    ka, al = data.kappa[sel], data.alpha[sel]
    if stage.name in ('longitudinal', 'combined'):
        if np.max(np.abs(ka)) >= 0.1:
            f.add('peak')
        if np.count_nonzero(ka > 0.03) >= 3 and np.count_nonzero(ka < -0.03) >= 3:
            f.add('both_signs')
    if stage.name in ('lateral', 'aligning'):
        if np.max(np.abs(al)) >= math.radians(6.0):
            f.add('peak')
        if (np.count_nonzero(al > math.radians(2.0)) >= 3
                and np.count_nonzero(al < -math.radians(2.0)) >= 3):
            f.add('both_signs')
    if stage.name == 'combined':
        comb = mk['combined'] & sel
        a_lv = levels(data.alpha[comb], ALPHA_GAP)[0]
        a_lv = a_lv[np.abs(a_lv) > ALPHA_ZERO]
        if a_lv.size >= 2:
            f.add('alpha_levels2')
        if np.any(a_lv > 0) and np.any(a_lv < 0):
            f.add('both_alpha')
        if 'both_signs' in f:
            f.add('both_kappa')
    nv = _count_levels(data.Vx[sel], 0.5)
    if nv >= 2:
        f.add('speeds2')
    if nv >= 3:
        f.add('speeds3')
    if np.any(np.abs(data.kappa[sel]) > 0.02):
        f.add('fx_varies')
    if np.any(np.abs(data.alpha[sel]) > math.radians(1.0)):
        f.add('fy_varies')
    return frozenset(f)


def _channel_rows(stage: Stage, data: Measurements) -> npt.NDArray[np.bool_]:
    """Rows where at least one channel of the stage is measured."""
    ok = np.zeros(len(data), dtype=bool)
    for c in stage.channels:
        if c in data.channels:
            ok |= np.isfinite(data.channels[c])
    return ok


def select(stage: Stage, feats: frozenset[str]) -> tuple[tuple[Coef, ...], tuple[str, ...]]:
    """Split a stage's coefficients into identifiable ones and the others.

    Parameters
    ----------
    stage : Stage
        The stage.
    feats : frozenset of str
        Data features (from `features`).

    Returns
    -------
    fitted : tuple of Coef
        Coefficients whose required features are all present.
    kept : tuple of str
        Names of the others, each with the first missing feature ('PDX3 (no camber ...)').
    """
    fitted, kept = [], []
    for c in stage.coefs:
        miss = [n for n in c.needs if n not in feats]
        if miss:
            kept.append(f'{c.name} (needs {FEATURES[miss[0]]})')
        else:
            fitted.append(c)
    return tuple(fitted), tuple(kept)


def stage_rows(stage: Stage, data: Measurements) -> npt.NDArray[np.bool_]:
    """Rows of `data` used by `stage` (its row set and at least one of its channels)."""
    return masks(data)[stage.rows] & _channel_rows(stage, data)
