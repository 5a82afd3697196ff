"""Characteristic plots of tires and fit-report figures; matplotlib is imported lazily.

`plot_tires` draws the views tire engineers look at first, for one or more .tir files
(line style = file, colour = condition): Fy-alpha and Mz-alpha at several loads and at several
inclinations, Fx-kappa at several loads, the combined-slip friction ellipse (Fy against Fx
over kappa sweeps at several slip angles), and the load dependence of the cornering stiffness
|Kya| and the slip stiffness Kxk. Measured points from a CSV (`fit.data` format) are overlaid
on the panel of their sweep, and the curve conditions then follow the data's levels.

`plot_fit` draws data (markers) against the fitted model (lines at the measured inputs) per
sweep. Both evaluate `steady_state.evaluate` with mode 111 (limit checks on, the file's own
validity ranges), i.e. the model as a simulation sees it.
"""

from collections.abc import Sequence
import math
import os
from typing import Any

import numpy as np

from pac2002_ros.fit.data import (
    ALPHA_GAP,
    ALPHA_ZERO,
    GAMMA_GAP,
    Measurements,
    levels,
    load_gap,
    masks,
    peak_and_slope,
    sweep_labels,
)

INSTALL_HINT = ("plotting needs matplotlib: pip install 'pac2002_ros[plot]' "
                '(or pip install matplotlib)')
STYLES = ('-', '--', ':', '-.')
LOADS = (0.5, 1.0, 1.5)                # x FNOMIN of the first file
CAMBERS_DEG = (-5.0, 0.0, 5.0)
ELLIPSE_ALPHAS_DEG = (1.0, 2.0, 4.0, 8.0)
N_POINTS = 121


def _figure(nrows: int, ncols: int, size: tuple[float, float]) -> Any:
    """Create a Figure (no pyplot state); ImportError with the install hint."""
    try:
        from matplotlib.figure import Figure
    except ImportError:
        raise ImportError(INSTALL_HINT) from None
    fig = Figure(figsize=size, layout='constrained')
    axes = fig.subplots(nrows, ncols, squeeze=False)
    return fig, axes


def _colors(n: int) -> list[Any]:
    from matplotlib import colormaps

    cmap = colormaps['tab10']
    return [cmap(i % 10) for i in range(n)]


def _eval(params: Any, Fz: Any, kappa: Any, alpha: Any, gamma: Any, mode: int) -> Any:
    from pac2002_ros.model.steady_state import evaluate

    n = max(np.size(v) for v in (Fz, kappa, alpha, gamma))
    return evaluate(params, np.broadcast_to(Fz, (n,)), np.broadcast_to(kappa, (n,)),
                    np.broadcast_to(alpha, (n,)), np.broadcast_to(gamma, (n,)), 0.0,
                    None, mode=mode)


def _conditions(ref: Any, data: Measurements | None) -> dict[str, Any]:
    """Curve conditions: the data's levels when given, else seed-like defaults."""
    Fz0 = float(ref.FNOMIN)
    c = {'loads': [x * Fz0 for x in LOADS], 'cambers': [math.radians(g) for g in CAMBERS_DEG],
         'ell_alphas': [math.radians(a) for a in ELLIPSE_ALPHAS_DEG],
         'alpha_max': math.radians(15.0), 'kappa_lim': (-0.5, 0.5), 'Fz0': Fz0}
    if data is None:
        return c
    mk = masks(data)
    lat = mk['lat_sweep']
    if lat.any():
        c['loads'] = list(levels(data.Fz[lat], load_gap(data.Fz))[0])
        c['cambers'] = list(levels(data.gamma[lat], GAMMA_GAP)[0])
        c['alpha_max'] = max(float(np.max(np.abs(data.alpha[lat]))), math.radians(2.0))
    comb = mk['combined']
    if comb.any():
        a = levels(data.alpha[comb], ALPHA_GAP)[0]
        c['ell_alphas'] = [float(x) for x in a if abs(x) > ALPHA_ZERO]
    if mk['kappa'].any():
        kmax = max(float(np.max(np.abs(data.kappa[mk['kappa']]))), 0.05)
        c['kappa_lim'] = (-kmax, kmax)           # both sides: show the extrapolation too
    c['Fz0'] = min(c['loads'], key=lambda f: abs(f - Fz0))
    return c


def _near(values: np.ndarray, target: float, gap: float) -> np.ndarray:
    return np.abs(values - target) <= 0.5 * gap


def plot_tires(params: Sequence[Any], output: str | os.PathLike, *,
               labels: Sequence[str] | None = None, data: Measurements | None = None,
               mode: int = 111, title: str | None = None) -> None:
    """Draw the characteristic curves of one or more tires into an image file.

    Parameters
    ----------
    params : sequence of TireParams
        The tires; the first one sets the default loads (0.5, 1, 1.5 FNOMIN).
    output : str or PathLike
        Image file (format from the extension, e.g. .png, .pdf, .svg).
    labels : sequence of str, optional
        Legend names (default: the files' `source`).
    data : Measurements, optional
        Measured points to overlay.
    mode : int, optional
        Evaluation mode (default 111).
    title : str, optional
        Figure title.

    Raises
    ------
    ImportError
        matplotlib is not installed (the message has the install hint).
    """
    fig, ax = _figure(3, 3, (15.0, 12.5))
    labels = list(labels) if labels else [os.path.basename(p.source) or f'tire {i + 1}'
                                          for i, p in enumerate(params)]
    cond = _conditions(params[0], data)
    a = np.linspace(-cond['alpha_max'], cond['alpha_max'], N_POINTS)
    k = np.linspace(*cond['kappa_lim'], N_POINTS)
    kk = np.linspace(-1.0, 1.0, 2 * N_POINTS)
    cl, cc, ce = (_colors(len(cond[n])) for n in ('loads', 'cambers', 'ell_alphas'))
    for j, p in enumerate(params):
        ls = STYLES[j % len(STYLES)]
        for i, fz in enumerate(cond['loads']):
            o = _eval(p, fz, 0.0, a, 0.0, mode)
            lab = f'Fz {fz:.0f} N' if j == 0 else None
            ax[0, 0].plot(np.degrees(a), o.Fy, ls, color=cl[i], label=lab)
            ax[1, 0].plot(np.degrees(a), o.Mz, ls, color=cl[i], label=lab)
            o = _eval(p, fz, k, 0.0, 0.0, mode)
            ax[0, 2].plot(k, o.Fx, ls, color=cl[i], label=lab)
        for i, g in enumerate(cond['cambers']):
            o = _eval(p, cond['Fz0'], 0.0, a, g, mode)
            lab = f'gamma {math.degrees(g):+.1f} deg' if j == 0 else None
            ax[0, 1].plot(np.degrees(a), o.Fy, ls, color=cc[i], label=lab)
            ax[1, 1].plot(np.degrees(a), o.Mz, ls, color=cc[i], label=lab)
        for i, al in enumerate(cond['ell_alphas']):
            o = _eval(p, cond['Fz0'], kk, al, 0.0, mode)
            lab = f'alpha {math.degrees(al):+.1f} deg' if j == 0 else None
            ax[1, 2].plot(o.Fx, o.Fy, ls, color=ce[i], label=lab)
        fz = np.linspace(0.05, 2.0, N_POINTS) * float(p.FNOMIN)
        o = _eval(p, fz, 0.0, 0.0, 0.0, mode)
        ax[2, 0].plot(fz, np.abs(o.Kya), ls, color='k', label=labels[j])
        ax[2, 1].plot(fz, o.Kxk, ls, color='k', label=labels[j])
        ax[2, 2].plot([], [], ls, color='k', label=labels[j])
    if data is not None:
        _overlay(ax, data, cond, cl, cc, ce)
    _decorate(ax, cond)
    ax[2, 2].axis('off')
    ax[2, 2].legend(loc='center', title='line style = file', frameon=False)
    fig.suptitle(title or f'PAC2002 characteristics (ISO-W; mode {mode})')
    fig.savefig(os.fspath(output))


def _overlay(ax: Any, data: Measurements, cond: dict[str, Any], cl: list[Any],
             cc: list[Any], ce: list[Any]) -> None:
    """Measured points on the panel of their sweep, coloured like the matching curve."""
    mk = masks(data)
    Fz0 = float(cond['Fz0'])
    gap = load_gap(data.Fz)
    ch = data.channels
    g0 = np.abs(data.gamma) <= 0.5 * GAMMA_GAP
    kw = {'s': 9, 'alpha': 0.6, 'linewidths': 0}
    for i, fz in enumerate(cond['loads']):
        at = _near(data.Fz, fz, gap)
        sel = mk['lateral'] & at & g0
        for c, axis in (('Fy', ax[0, 0]), ('Mz', ax[1, 0])):
            if c in ch:
                axis.scatter(np.degrees(data.alpha[sel]), ch[c][sel], color=cl[i], **kw)
        sel = mk['longitudinal'] & at & g0
        if 'Fx' in ch:
            ax[0, 2].scatter(data.kappa[sel], ch['Fx'][sel], color=cl[i], **kw)
    at0 = _near(data.Fz, Fz0, gap)
    for i, g in enumerate(cond['cambers']):
        sel = mk['lateral'] & at0 & _near(data.gamma, g, GAMMA_GAP)
        for c, axis in (('Fy', ax[0, 1]), ('Mz', ax[1, 1])):
            if c in ch:
                axis.scatter(np.degrees(data.alpha[sel]), ch[c][sel], color=cc[i], **kw)
    if 'Fx' in ch and 'Fy' in ch:
        for i, al in enumerate(cond['ell_alphas']):
            sel = mk['combined'] & at0 & g0 & _near(data.alpha, al, ALPHA_GAP)
            ax[1, 2].scatter(ch['Fx'][sel], ch['Fy'][sel], color=ce[i], **kw)
    for which, axis in (('lateral', ax[2, 0]), ('longitudinal', ax[2, 1])):
        t = peak_and_slope(data, which)
        if t is not None:
            axis.scatter(t['Fz'], np.abs(t['K']), marker='o', color='tab:red', zorder=3,
                         label='data: secant slope near 0')


def _decorate(ax: Any, cond: dict[str, Any]) -> None:
    fz0 = f'Fz {cond["Fz0"]:.0f} N'
    spec = [
        (ax[0, 0], 'Fy - alpha, gamma 0', 'alpha [deg]', 'Fy [N]'),
        (ax[0, 1], f'Fy - alpha, {fz0}', 'alpha [deg]', 'Fy [N]'),
        (ax[0, 2], 'Fx - kappa, alpha 0, gamma 0', 'kappa [-]', 'Fx [N]'),
        (ax[1, 0], 'Mz - alpha, gamma 0', 'alpha [deg]', 'Mz [N m]'),
        (ax[1, 1], f'Mz - alpha, {fz0}', 'alpha [deg]', 'Mz [N m]'),
        (ax[1, 2], f'friction ellipse, kappa -1..1, {fz0}', 'Fx [N]', 'Fy [N]'),
        (ax[2, 0], 'cornering stiffness |Kya| (alpha 0)', 'Fz [N]', '|Kya| [N/rad]'),
        (ax[2, 1], 'slip stiffness Kxk (kappa 0)', 'Fz [N]', 'Kxk [N]'),
    ]
    for axis, title, xl, yl in spec:
        axis.set_title(title, fontsize=10)
        axis.set_xlabel(xl)
        axis.set_ylabel(yl)
        axis.grid(True, alpha=0.3)
        if axis.get_legend_handles_labels()[0]:
            axis.legend(fontsize=8)


def plot_fit(data: Measurements, params: Any, output: str | os.PathLike, *,
             start: Any = None, mode: int = 111, title: str | None = None) -> None:
    """Draw measured points against the fitted model, sweep by sweep.

    Panels: pure longitudinal Fx-kappa, pure lateral Fy-alpha and Mz-alpha, and combined
    Fx, Fy, Mz against kappa. Lines are the model at the measured inputs (sorted along the
    swept variable), markers the measurements; a dotted grey line shows `start` if given.

    Parameters
    ----------
    data : Measurements
        The measurements.
    params : TireParams
        The fitted model.
    output : str or PathLike
        Image file.
    start : TireParams, optional
        Start parameters, drawn for comparison.
    mode : int, optional
        Evaluation mode (default 111).
    title : str, optional
        Figure title.

    Raises
    ------
    ImportError
        matplotlib is not installed (the message has the install hint).
    """
    from pac2002_ros.fit.report import model_outputs

    fig, ax = _figure(2, 3, (16.0, 9.5))
    mk = masks(data)
    labels = np.array(sweep_labels(data), dtype=object)
    fit_out = model_outputs(params, data, mode)
    start_out = model_outputs(start, data, mode) if start is not None else None
    panels = [
        (ax[0, 0], 'pure longitudinal: Fx', mk['lon_sweep'], data.kappa, 'Fx', 'kappa [-]'),
        (ax[0, 1], 'pure lateral: Fy', mk['lat_sweep'], np.degrees(data.alpha), 'Fy',
         'alpha [deg]'),
        (ax[0, 2], 'pure lateral: Mz', mk['lat_sweep'], np.degrees(data.alpha), 'Mz',
         'alpha [deg]'),
        (ax[1, 0], 'combined: Fx', mk['combined'], data.kappa, 'Fx', 'kappa [-]'),
        (ax[1, 1], 'combined: Fy', mk['combined'], data.kappa, 'Fy', 'kappa [-]'),
        (ax[1, 2], 'combined: Mz', mk['combined'], data.kappa, 'Mz', 'kappa [-]'),
    ]
    for axis, name, rows, x, c, xl in panels:
        axis.set_title(name, fontsize=10)
        axis.set_xlabel(xl)
        axis.set_ylabel(f'{c} [{"N" if c.startswith("F") else "N m"}]')
        axis.grid(True, alpha=0.3)
        if c not in data.channels or not rows.any():
            axis.text(0.5, 0.5, 'no data', ha='center', va='center', transform=axis.transAxes)
            continue
        sweeps = [s for s in dict.fromkeys(labels[rows])      # >= 4 points: a real sweep
                  if np.count_nonzero(rows & (labels == s)) >= 4]
        colors = _colors(len(sweeps))
        for s, col in zip(sweeps, colors, strict=True):
            idx = np.flatnonzero(rows & (labels == s))
            idx = idx[np.argsort(x[idx], kind='stable')]
            axis.scatter(x[idx], data.channels[c][idx], s=8, color=col, alpha=0.6,
                         linewidths=0)
            axis.plot(x[idx], getattr(fit_out, c)[idx], '-', color=col, lw=1.2,
                      label=s if len(sweeps) <= 12 else None)
            if start_out is not None:
                axis.plot(x[idx], getattr(start_out, c)[idx], ':', color='0.5', lw=0.8)
        if len(sweeps) <= 12:
            axis.legend(fontsize=6)
    fig.suptitle(title or f'fit: {data.source} (markers: data, lines: fitted model, mode '
                 f'{mode})')
    fig.savefig(os.fspath(output))
