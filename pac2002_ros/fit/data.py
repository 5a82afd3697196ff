"""Measurement tables for identification: CSV reading and writing, sweep classification.

CSV format (one header line, ',' ';' or tab separated, names case-insensitive, '#' starts a
comment line; `pac2002_ros.csv_input`):

* required inputs, SI and ISO-W as the model: ``Fz`` [N] (load magnitude, > 0), ``kappa`` [-]
  (longitudinal slip, braking < 0), ``alpha`` [rad] (slip angle, a positive alpha gives a
  negative Fy), ``gamma`` [rad] (inclination), ``Vx`` [m/s] (forward speed of the wheel centre);
* measured channels, at least one: ``Fx`` ``Fy`` [N], ``Mz`` ``Mx`` ``My`` [N m], ISO-W signs
  (braking Fx < 0, Fy < 0 and Mz > 0 for a small positive alpha, My < 0 when rolling forward);
* optional ``sweep`` (any text): a sweep label, used only to group the report. Other columns
  (for instance the 30 columns written by ``pac2002 eval``) are ignored.

Rows with a missing or non-finite input, or with Fz <= 0, are dropped with one warning that
counts them; a missing or non-finite value in a channel only removes that channel of that row.
"""

import csv
import dataclasses
import logging
import math
import os

import numpy as np
import numpy.typing as npt

from pac2002_ros.csv_input import check_angles, read_csv
from pac2002_ros.errors import FitError

logger = logging.getLogger(__name__)

Array = npt.NDArray[np.float64]

INPUTS = ('Fz', 'kappa', 'alpha', 'gamma', 'Vx')          # required CSV columns (SI, ISO-W)
CHANNELS = ('Fx', 'Fy', 'Mz', 'Mx', 'My')                  # measurable outputs
SWEEP = 'sweep'                                            # optional label column

KAPPA_FREE = 0.01            # |kappa| <= this is free rolling (pure lateral row) [-]
ALPHA_ZERO = math.radians(0.25)   # |alpha| <= this is zero slip angle (pure longitudinal row)
GAMMA_GAP = math.radians(0.5)     # camber levels further apart than this are distinct [rad]
ALPHA_GAP = math.radians(0.5)     # slip-angle levels of kappa sweeps [rad]
LOAD_GAP = 0.1                    # load levels further apart than 0.1 x the largest load


@dataclasses.dataclass(frozen=True, eq=False)
class Measurements:
    """A measurement table: inputs, channels (NaN where not measured) and sweep labels.

    Attributes
    ----------
    Fz, kappa, alpha, gamma, Vx : ndarray, shape (N,)
        Inputs [N], [-], [rad], [rad], [m/s].
    channels : dict of str to ndarray (N,)
        Measured Fx, Fy [N] and Mz, Mx, My [N m] present in the source; NaN = not measured.
    sweep : tuple of str, length N
        Sweep label per row ('' when the source has none; see `sweep_labels`).
    source : str
        File name or a description.
    """

    Fz: Array
    kappa: Array
    alpha: Array
    gamma: Array
    Vx: Array
    channels: dict[str, Array]
    sweep: tuple[str, ...] = ()
    source: str = '<memory>'

    def __len__(self) -> int:
        return int(self.Fz.shape[0])

    def subset(self, mask: npt.NDArray[np.bool_]) -> 'Measurements':
        """Return the rows where `mask` is True.

        Parameters
        ----------
        mask : ndarray of bool, shape (N,)
            Rows to keep.

        Returns
        -------
        Measurements
            A new table with the selected rows.
        """
        idx = np.flatnonzero(mask)
        return Measurements(
            self.Fz[idx], self.kappa[idx], self.alpha[idx], self.gamma[idx], self.Vx[idx],
            {k: v[idx] for k, v in self.channels.items()},
            tuple(self.sweep[i] for i in idx) if self.sweep else (), self.source)


def make_measurements(
    Fz: npt.ArrayLike, kappa: npt.ArrayLike, alpha: npt.ArrayLike, gamma: npt.ArrayLike,
    Vx: npt.ArrayLike, channels: dict[str, npt.ArrayLike], sweep: tuple[str, ...] = (),
    source: str = '<memory>',
) -> Measurements:
    """Build a validated table from arrays (same rules as `read_measurements`).

    Parameters
    ----------
    Fz, kappa, alpha, gamma, Vx : array_like, shape (N,)
        Inputs [N], [-], [rad], [rad], [m/s]; scalars are broadcast.
    channels : dict of str to array_like (N,)
        Measured channels, keys among `CHANNELS`.
    sweep : tuple of str, optional
        Sweep labels, length N (or empty).
    source : str, optional
        Name used in messages.

    Returns
    -------
    Measurements
        Rows with invalid inputs dropped (one warning), channels as float arrays.

    Raises
    ------
    FitError
        Unknown channel, no channel, length mismatch or no valid row.
    """
    Fz = np.atleast_1d(np.asarray(Fz, dtype=float))
    n = Fz.shape[0]
    cols = {}
    for name, v in zip(INPUTS, (Fz, kappa, alpha, gamma, Vx), strict=True):
        a = np.atleast_1d(np.asarray(v, dtype=float))
        if a.shape == (1,) and n != 1:
            a = np.full(n, a[0])
        if a.shape != (n,):
            raise FitError(f'{source}: column {name} has shape {a.shape}, expected ({n},)')
        cols[name] = a
    chans = {}
    for name, v in channels.items():
        if name not in CHANNELS:
            raise FitError(f'{source}: unknown channel {name!r}; known: {", ".join(CHANNELS)}')
        a = np.atleast_1d(np.asarray(v, dtype=float))
        if a.shape != (n,):
            raise FitError(f'{source}: channel {name} has shape {a.shape}, expected ({n},)')
        chans[name] = np.where(np.isfinite(a), a, np.nan)
    if not chans:
        raise FitError(f'{source}: no measured channel; give at least one of '
                       f'{", ".join(CHANNELS)}')
    if sweep and len(sweep) != n:
        raise FitError(f'{source}: {len(sweep)} sweep labels for {n} rows')
    ok = np.ones(n, dtype=bool)
    for a in cols.values():
        ok &= np.isfinite(a)
    bad_input = int(np.count_nonzero(~ok))
    nonpos = int(np.count_nonzero(ok & ~(cols['Fz'] > 0.0)))
    ok &= cols['Fz'] > 0.0
    no_data = ok & ~np.any([np.isfinite(a) for a in chans.values()], axis=0)
    ok &= ~no_data
    if not ok.all():
        first = [int(i) for i in np.flatnonzero(~ok)[:5]]
        logger.warning(
            '%s: dropped %d of %d rows (%d with a missing/non-finite input, %d with Fz <= 0, '
            '%d without any finite channel); first dropped row indices %s',
            source, n - int(ok.sum()), n, bad_input, nonpos, int(no_data.sum()), first)
    if not ok.any():
        raise FitError(f'{source}: no valid row (all {n} rows dropped)')
    m = Measurements(cols['Fz'], cols['kappa'], cols['alpha'], cols['gamma'], cols['Vx'],
                     chans, tuple(str(s) for s in sweep), source)
    return m if ok.all() else m.subset(ok)


def read_measurements(path: str | os.PathLike, degrees: bool = False) -> Measurements:
    """Read a measurement CSV (format in the module docstring).

    Parameters
    ----------
    path : str or PathLike
        CSV file (``,`` ``;`` or tab separated; `pac2002_ros.csv_input`).
    degrees : bool, optional
        alpha and gamma are in degrees (converted to radians); without it a column that
        looks like degrees draws a warning.

    Returns
    -------
    Measurements
        The valid rows.

    Raises
    ------
    FitError
        Unreadable file, missing required columns, no channel column, or a non-numeric cell
        (the message names file, line and column).
    """
    path = os.fspath(path)
    table = read_csv(path, FitError, 'measurement file')
    canon = table.index((*INPUTS, *CHANNELS, SWEEP))
    missing = [name for name in INPUTS if canon[name] is None]
    if missing:
        raise FitError(f'{path}:{table.header_line}: missing required column(s) '
                       f'{", ".join(missing)} (need {", ".join(INPUTS)}; have '
                       f'{", ".join(table.header)})')
    present = [c for c in CHANNELS if canon[c] is not None]
    if not present:
        raise FitError(f'{path}:{table.header_line}: no measured channel column; need at '
                       f'least one of {", ".join(CHANNELS)}')
    if not table.rows:
        raise FitError(f'{path}: no data rows after the header')
    data = {name: np.asarray(table.column(name, canon[name], FitError, na=True))
            for name in (*INPUTS, *present)}
    check_angles(data, ('alpha', 'gamma'), degrees, path)
    labels: list[str] = []
    if canon[SWEEP] is not None:
        j = canon[SWEEP]
        labels = [row[j].strip() if j < len(row) else '' for _, row in table.rows]
    return make_measurements(*(data[name] for name in INPUTS),
                             channels={c: data[c] for c in present},
                             sweep=tuple(labels), source=path)


def write_measurements(m: Measurements, path: str | os.PathLike) -> None:
    """Write a table in the CSV format of `read_measurements` (sweep label first if any).

    Parameters
    ----------
    m : Measurements
        The table.
    path : str or PathLike
        Output file.
    """
    names = [*INPUTS, *[c for c in CHANNELS if c in m.channels]]
    cols = [getattr(m, n) if n in INPUTS else m.channels[n] for n in names]
    with open(path, 'w', newline='', encoding='utf-8') as f:
        w = csv.writer(f)
        w.writerow(([SWEEP] if m.sweep else []) + names)
        for i in range(len(m)):
            w.writerow(([m.sweep[i]] if m.sweep else []) + [repr(float(c[i])) for c in cols])


def load_gap(Fz: Array) -> float:
    """Gap between distinct load levels: LOAD_GAP x the largest load of the data [N]."""
    return LOAD_GAP * float(np.max(Fz)) if Fz.size else 1.0


def levels(values: Array, gap: float) -> tuple[Array, Array]:
    """Cluster values into levels separated by more than `gap`.

    Parameters
    ----------
    values : ndarray, shape (N,)
        Values to cluster.
    gap : float
        Minimum distance between two levels (same unit as `values`).

    Returns
    -------
    centres : ndarray, shape (L,)
        Median of each level, ascending.
    index : ndarray of int, shape (N,)
        Level of each value.
    """
    if values.size == 0:
        return np.zeros(0), np.zeros(0, dtype=int)
    order = np.argsort(values, kind='stable')
    s = values[order]
    starts = np.concatenate(([0], np.flatnonzero(np.diff(s) > gap) + 1))
    lab_sorted = np.zeros(s.size, dtype=int)
    lab_sorted[starts[1:]] = 1
    lab_sorted = np.cumsum(lab_sorted)
    index = np.empty(values.size, dtype=int)
    index[order] = lab_sorted
    centres = np.array([np.median(s[lab_sorted == k]) for k in range(len(starts))])
    return centres, index


def masks(m: Measurements) -> dict[str, npt.NDArray[np.bool_]]:
    """Row sets of the stages: which rows carry pure-slip or combined-slip information.

    Parameters
    ----------
    m : Measurements
        The table.

    Returns
    -------
    dict
        ``longitudinal`` (|alpha| <= ALPHA_ZERO), ``lateral`` (|kappa| <= KAPPA_FREE),
        ``combined`` (neither), ``kappa`` (|kappa| > KAPPA_FREE: longitudinal or combined
        slip) and ``all``. The pure sets overlap at alpha = kappa = 0; ``lon_sweep`` and
        ``lat_sweep`` are the pure sets without that point (the rows that carry the slip).
    """
    lon = np.abs(m.alpha) <= ALPHA_ZERO
    lat = np.abs(m.kappa) <= KAPPA_FREE
    return {'longitudinal': lon, 'lateral': lat, 'combined': ~lon & ~lat,
            'lon_sweep': lon & ~lat, 'lat_sweep': lat & ~lon,
            'kappa': ~lat, 'all': np.ones(len(m), dtype=bool)}


def sweep_labels(m: Measurements) -> tuple[str, ...]:
    """Sweep label of every row: the CSV's ``sweep`` column, or derived from the levels.

    Derived labels partition the rows by load level, camber level and slip condition:
    free-rolling rows form the lateral sweep; the others are grouped by slip-angle level
    (longitudinal at alpha = 0, combined otherwise).

    Parameters
    ----------
    m : Measurements
        The table.

    Returns
    -------
    tuple of str
        One label per row.
    """
    if m.sweep and any(m.sweep):
        return m.sweep
    fz_c, fz_i = levels(m.Fz, load_gap(m.Fz))
    g_c, g_i = levels(m.gamma, GAMMA_GAP)
    lat = np.abs(m.kappa) <= KAPPA_FREE
    a_c, a_i = levels(np.where(lat, 0.0, m.alpha), ALPHA_GAP)
    out = []
    for k in range(len(m)):
        where = f'Fz={fz_c[fz_i[k]]:.0f} N, gamma={math.degrees(g_c[g_i[k]]):+.1f} deg'
        if lat[k]:
            out.append(f'lateral {where}')
        elif abs(a_c[a_i[k]]) <= ALPHA_ZERO:
            out.append(f'longitudinal {where}')
        else:
            out.append(f'combined alpha={math.degrees(a_c[a_i[k]]):+.1f} deg, {where}')
    return tuple(out)


def peak_and_slope(m: Measurements, which: str) -> dict[str, Array] | None:
    """Peak friction and slip stiffness per load level of the pure sweeps at gamma ~ 0.

    Peak friction = max |F| / mean Fz of the level; slip stiffness = slope of a straight
    line through the points with |kappa| <= 0.025 (Fx) or |alpha| <= 1 deg (Fy).

    Parameters
    ----------
    m : Measurements
        The table.
    which : str
        'longitudinal' (Fx vs kappa) or 'lateral' (Fy vs alpha).

    Returns
    -------
    dict or None
        ``Fz`` [N], ``mu`` [-], ``K`` [N per unit slip or N/rad] per level; None when the
        data have no such sweep.
    """
    chan, slip, lim = (('Fx', m.kappa, 0.025) if which == 'longitudinal' else
                       ('Fy', m.alpha, math.radians(1.0)))
    if chan not in m.channels:
        return None
    y = m.channels[chan]
    mk = masks(m)
    rows = mk[which] & np.isfinite(y) & (np.abs(m.gamma) < GAMMA_GAP)
    if np.count_nonzero(rows) < 6:
        return None
    fz_c, fz_i = levels(m.Fz[rows], load_gap(m.Fz))
    Fz, mu, K = [], [], []
    for k in range(fz_c.size):
        idx = np.flatnonzero(rows)[fz_i == k]
        near = idx[np.abs(slip[idx]) <= lim]
        if near.size < 3 or np.ptp(slip[near]) <= 0.0:
            continue
        Fz.append(float(np.mean(m.Fz[idx])))
        mu.append(float(np.max(np.abs(y[idx])) / np.mean(m.Fz[idx])))
        K.append(float(np.polyfit(slip[near], y[near], 1)[0]))
    if not Fz:
        return None
    return {'Fz': np.array(Fz), 'mu': np.array(mu), 'K': np.array(K)}
