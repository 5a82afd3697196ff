"""The measurement programs of the seed paper as data, and synthetic data generated from them.

Seed §3.2, Table 1 (full program) and Table 2 (reduced program), for a tire of nominal load
Fz0 (= FNOMIN of the template):

=======================  ================  ===================  ==============  ============
slip condition           load              slip angle           inclination     long. slip
=======================  ================  ===================  ==============  ============
full: pure lateral       0.5, 1, 1.5 Fz0   -12 ... 12 deg       -5, 0, 5 deg    free rolling
full: pure longitudinal  0.5, 1, 1.5 Fz0   0                    -5, 0, 5 deg    -100 ... 100 %
full: combined           0.5, 1, 1.5 Fz0   -2, 2, 5, 8 deg      -5, 0, 5 deg    -100 ... 100 %
reduced: pure lateral    0.5, 1, 1.5 Fz0   -12 ... 12 deg       -5, 0, 5 deg    free rolling
reduced: pure longit.    0.5, 1, 1.5 Fz0   0                    0               -100 ... 0 %
reduced: combined        0.5, 1, 1.5 Fz0   -2, 2, 5, 8 deg      0               -100 ... 0 %
=======================  ================  ===================  ==============  ============

The tables give ranges, not point spacing; the grids here (0.5 deg in slip angle, kappa every
0.01 up to |kappa| = 0.2 then every 0.05) are this package's choice [R].

[R] pinned by test_kappa_grid_is_dense_near_zero.
"""

import math
from typing import NamedTuple

import numpy as np

from pac2002_ros.fit.data import CHANNELS, Measurements, make_measurements

# [R] below: pinned by test_program_inputs_cover_the_tables
ALPHA_STEP_DEG = 0.5          # slip-angle spacing of the lateral sweeps [deg] [R]
# [R] below: pinned by test_kappa_grid_is_dense_near_zero
KAPPA_FINE = (0.2, 0.01)      # |kappa| <= 0.2 every 0.01 [R]
# [R] below: pinned by test_kappa_grid_is_dense_near_zero
KAPPA_COARSE = 0.05           # beyond: every 0.05 [R]


class Condition(NamedTuple):
    """One row of a measurement-program table.

    Attributes
    ----------
    name : str
        'pure lateral', 'pure longitudinal' or 'combined'.
    loads : tuple of float
        Loads as multiples of Fz0 [-].
    alpha_deg : tuple of float
        Fixed slip angles [deg]; empty when the slip angle is swept.
    alpha_range_deg : tuple of float or None
        Swept slip-angle range (lo, hi) [deg], None when fixed.
    gamma_deg : tuple of float
        Inclination angles [deg].
    kappa_range : tuple of float or None
        Swept longitudinal-slip range (lo, hi) [-] (seed: percent / 100); None = free rolling.
    """

    name: str
    loads: tuple[float, ...]
    alpha_deg: tuple[float, ...]
    alpha_range_deg: tuple[float, float] | None
    gamma_deg: tuple[float, ...]
    kappa_range: tuple[float, float] | None


LOADS = (0.5, 1.0, 1.5)
CAMBERS = (-5.0, 0.0, 5.0)
COMBINED_ALPHAS = (-2.0, 2.0, 5.0, 8.0)

PROGRAMS: dict[str, tuple[Condition, ...]] = {
    'full': (                                                          # seed Table 1
        Condition('pure lateral', LOADS, (), (-12.0, 12.0), CAMBERS, None),
        Condition('pure longitudinal', LOADS, (0.0,), None, CAMBERS, (-1.0, 1.0)),
        Condition('combined', LOADS, COMBINED_ALPHAS, None, CAMBERS, (-1.0, 1.0)),
    ),
    'reduced': (                                                       # seed Table 2
        Condition('pure lateral', LOADS, (), (-12.0, 12.0), CAMBERS, None),
        Condition('pure longitudinal', LOADS, (0.0,), None, (0.0,), (-1.0, 0.0)),
        Condition('combined', LOADS, COMBINED_ALPHAS, None, (0.0,), (-1.0, 0.0)),
    ),
}


def kappa_grid(lo: float, hi: float) -> np.ndarray:
    """Longitudinal-slip points of a sweep over [lo, hi] [-], denser near zero [R].

    [R] pinned by test_kappa_grid_is_dense_near_zero.
    """
    lim, step = KAPPA_FINE
    fine = np.arange(-round(lim / step), round(lim / step) + 1) * step
    n = round(1.0 / KAPPA_COARSE)
    coarse = np.arange(-n, n + 1) * KAPPA_COARSE
    g = np.unique(np.round(np.concatenate((fine, coarse)), 12))
    return g[(g >= lo - 1e-12) & (g <= hi + 1e-12)]


def alpha_grid(lo_deg: float, hi_deg: float) -> np.ndarray:
    """Slip-angle points of a sweep over [lo, hi] deg, every ALPHA_STEP_DEG, in [rad]."""
    n = round((hi_deg - lo_deg) / ALPHA_STEP_DEG)
    return np.radians(lo_deg + ALPHA_STEP_DEG * np.arange(n + 1))


class Inputs(NamedTuple):
    """Input rows of a program: arrays (N,) [N], [-], [rad], [rad] and a label per row."""

    Fz: np.ndarray
    kappa: np.ndarray
    alpha: np.ndarray
    gamma: np.ndarray
    sweep: tuple[str, ...]


def program_inputs(program: str | tuple[Condition, ...], FNOMIN: float) -> Inputs:
    """Expand a program into input rows, one sweep after the other.

    Parameters
    ----------
    program : str or tuple of Condition
        'full', 'reduced' or an explicit table.
    FNOMIN : float
        Nominal load Fz0 [N].

    Returns
    -------
    Inputs
        Fz [N], kappa [-], alpha [rad], gamma [rad] and sweep labels.
    """
    table = PROGRAMS[program] if isinstance(program, str) else program
    Fz, ka, al, ga, lab = [], [], [], [], []
    for c in table:
        for load in c.loads:
            for g in c.gamma_deg:
                where = f'Fz={load:g}Fz0, gamma={g:+g} deg'
                if c.alpha_range_deg is not None:
                    a = alpha_grid(*c.alpha_range_deg)
                    k = np.zeros_like(a)
                    sweeps = [(k, a, f'{c.name} {where}')]
                else:
                    sweeps = []
                    for a0 in c.alpha_deg:
                        k = kappa_grid(*c.kappa_range)
                        label = (f'{c.name} {where}' if a0 == 0.0 else
                                 f'{c.name} alpha={a0:+g} deg, {where}')
                        sweeps.append((k, np.full(k.shape, math.radians(a0)), label))
                for k, a, label in sweeps:
                    Fz.append(np.full(k.shape, load * FNOMIN))
                    ka.append(k)
                    al.append(a)
                    ga.append(np.full(k.shape, math.radians(g)))
                    lab += [label] * k.size
    return Inputs(np.concatenate(Fz), np.concatenate(ka), np.concatenate(al),
                  np.concatenate(ga), tuple(lab))


def generate(params: object, program: str | tuple[Condition, ...] = 'reduced',
             channels: tuple[str, ...] = ('Fx', 'Fy', 'Mz'), noise: float = 0.0,
             seed: int | None = 0, Vx: float | None = None, mode: int = 111) -> Measurements:
    """Synthetic measurements of a program from a tire model, optionally with noise.

    Noise definition (used by the tests and the report): channel c gets independent Gaussian
    noise of standard deviation ``sigma_c = noise * max|c|``, the peak absolute noise-free
    value of that channel over the whole generated set.

    Parameters
    ----------
    params : TireParams
        The tire that produces the data.
    program : str or tuple of Condition, optional
        'reduced' (seed Table 2, default), 'full' (Table 1) or an explicit table.
    channels : tuple of str, optional
        Channels to record, among Fx, Fy, Mz, Mx, My.
    noise : float, optional
        Relative noise level (0.01 = 1 %), see above.
    seed : int or None, optional
        Seed of numpy's default_rng.
    Vx : float or None, optional
        Speed [m/s]; None = the tire's LONGVL.
    mode : int, optional
        Evaluation mode (default 111). The tire's validity ranges are first widened to
        enclose the program, so that no input is clamped (a real tire has no such limits);
        the E <= 1 clamps of mode 111 stay.

    Returns
    -------
    Measurements
        The data, with sweep labels.
    """
    from pac2002_ros.fit.residuals import widen_ranges
    from pac2002_ros.model.steady_state import evaluate

    FNOMIN = float(params.FNOMIN)  # type: ignore[attr-defined]
    inp = program_inputs(program, FNOMIN)
    params = widen_ranges(params, inp)[0]     # measured inputs are never saturated
    v = float(params.LONGVL if Vx is None else Vx)  # type: ignore[attr-defined]
    out = evaluate(params, inp.Fz, inp.kappa, inp.alpha, inp.gamma, 0.0,
                   np.full(inp.Fz.shape, v), mode=mode)
    rng = np.random.default_rng(seed)
    data = {}
    for c in channels:
        if c not in CHANNELS:
            raise ValueError(f'unknown channel {c!r}; known: {", ".join(CHANNELS)}')
        clean = np.asarray(getattr(out, c), dtype=float)
        sigma = noise * float(np.max(np.abs(clean)))
        data[c] = clean + (rng.normal(0.0, sigma, clean.shape) if sigma > 0 else 0.0)
    return make_measurements(inp.Fz, inp.kappa, inp.alpha, inp.gamma, v, data,
                             sweep=inp.sweep, source=f'synthetic {program_name(program)}')


def program_name(program: str | tuple[Condition, ...]) -> str:
    """Name of a program for messages."""
    return program if isinstance(program, str) else 'custom program'


def coverage(program: str, data: Measurements, FNOMIN: float) -> list[str]:
    """Compare a data set with a program table and list what the data lack.

    Parameters
    ----------
    program : str
        'full' or 'reduced'.
    data : Measurements
        The measurements.
    FNOMIN : float
        Nominal load Fz0 [N].

    Returns
    -------
    list of str
        One message per missing condition (empty when the data cover the program).
    """
    from pac2002_ros.fit.data import masks

    msgs = []
    mk = masks(data)
    rows = {'pure lateral': mk['lateral'], 'pure longitudinal': mk['longitudinal'] & mk['kappa'],
            'combined': mk['combined']}
    for c in PROGRAMS[program]:
        sel = rows[c.name]
        if not sel.any():
            msgs.append(f'{c.name}: no rows (program {program} expects this condition)')
            continue
        fz = data.Fz[sel] / FNOMIN
        for load in c.loads:
            if not np.any(np.abs(fz - load) < 0.1):
                msgs.append(f'{c.name}: no rows near {load:g} Fz0')
        g = np.degrees(data.gamma[sel])
        for g0 in c.gamma_deg:
            if not np.any(np.abs(g - g0) < 0.5):
                msgs.append(f'{c.name}: no rows at gamma = {g0:+g} deg')
        if c.alpha_range_deg is not None:
            a = np.degrees(data.alpha[sel])
            lo, hi = c.alpha_range_deg
            if a.min() > lo + 1.0 or a.max() < hi - 1.0:
                msgs.append(f'{c.name}: slip angle covers {a.min():.1f}..{a.max():.1f} deg, '
                            f'program {lo:g}..{hi:g} deg')
        else:
            a = np.degrees(data.alpha[sel])
            for a0 in c.alpha_deg:
                if a0 != 0.0 and not np.any(np.abs(a - a0) < 0.5):
                    msgs.append(f'{c.name}: no kappa sweep at alpha = {a0:+g} deg')
        if c.kappa_range is not None:
            k = data.kappa[sel]
            lo, hi = c.kappa_range
            if k.min() > lo + 0.05 or k.max() < hi - 0.05:
                msgs.append(f'{c.name}: kappa covers {k.min():.2f}..{k.max():.2f}, program '
                            f'{lo:g}..{hi:g}')
    return msgs


__all__ = ['PROGRAMS', 'Condition', 'Inputs', 'coverage', 'generate', 'program_inputs']
