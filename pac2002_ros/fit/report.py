"""Text report of a fit: stages, coefficients, RMS error per channel and per sweep.

The RMS error of a channel is sqrt(mean((model - measured)^2)) over the rows where the channel
was measured, with the model evaluated at the measured inputs (mode 111 and the fitted file's
ranges). It is also given relative to the channel's peak |measured value|: with Gaussian noise
of sigma = 1 % of that peak, a perfect fit reports about 1 %.
"""

import textwrap
from typing import Any, NamedTuple

import numpy as np

from pac2002_ros.fit.data import CHANNELS, Measurements, sweep_labels
from pac2002_ros.fit.residuals import FIT_MODE

UNIT = {'Fx': 'N', 'Fy': 'N', 'Mz': 'N m', 'Mx': 'N m', 'My': 'N m'}


class RmsRow(NamedTuple):
    """One line of the RMS table: a sweep (or 'all') and a channel."""

    sweep: str
    channel: str
    n: int
    rms: float          # [N] or [N m]
    peak: float         # peak |measured| of the channel over the whole data set
    rel: float          # rms / peak [-]


def model_outputs(params: Any, data: Measurements, mode: int = FIT_MODE) -> Any:
    """Evaluate the model (steady_state.evaluate) at the measured inputs."""
    from pac2002_ros.model.steady_state import evaluate

    return evaluate(params, data.Fz, data.kappa, data.alpha, data.gamma, 0.0, data.Vx,
                    mode=mode)


def rms_table(params: Any, data: Measurements, mode: int = FIT_MODE) -> list[RmsRow]:
    """RMS error per channel, overall ('all') and per sweep.

    Parameters
    ----------
    params : TireParams
        The model.
    data : Measurements
        The measurements.
    mode : int, optional
        Evaluation mode.

    Returns
    -------
    list of RmsRow
        'all' rows first (one per channel), then one per sweep and channel.
    """
    out = model_outputs(params, data, mode)
    labels = np.array(sweep_labels(data), dtype=object)
    rows: list[RmsRow] = []
    per_sweep: list[RmsRow] = []
    order = list(dict.fromkeys(labels))
    for c in CHANNELS:
        if c not in data.channels:
            continue
        meas = data.channels[c]
        ok = np.isfinite(meas)
        if not ok.any():
            continue
        err = np.asarray(getattr(out, c)) - meas
        peak = float(np.max(np.abs(meas[ok]))) or 1.0
        r = float(np.sqrt(np.mean(err[ok] ** 2)))
        rows.append(RmsRow('all', c, int(ok.sum()), r, peak, r / peak))
        for lab in order:
            sel = ok & (labels == lab)
            if sel.any():
                r = float(np.sqrt(np.mean(err[sel] ** 2)))
                per_sweep.append(RmsRow(str(lab), c, int(sel.sum()), r, peak, r / peak))
    return rows + per_sweep


def changed_coefficients(result: Any) -> list[tuple[str, float, float]]:
    """(name, start, fitted) of every fitted coefficient, in stage order."""
    seen = []
    for s in result.stages:
        for n in s.fitted:
            seen.append((n, float(getattr(result.start, n)), float(getattr(result.params, n))))
    return seen


def format_report(result: Any, data: Measurements, *, template: str = '',
                  output: str = '') -> str:
    """Format the text report of a fit.

    Parameters
    ----------
    result : FitResult
        Outcome of `identify.fit`.
    data : Measurements
        The measurements that were fitted.
    template : str, optional
        Template file name (for the header).
    output : str, optional
        Output file name (for the header).

    Returns
    -------
    str
        Multi-line report, ending with a newline.
    """
    p = result.params
    lines = [f'pac2002 fit report: {data.source}, {len(data)} rows, channels '
             f'{", ".join(c for c in CHANNELS if c in data.channels)}']
    if template:
        lines.append(f'template: {template} (FNOMIN {p.FNOMIN:g} N, R0 '
                     f'{p.UNLOADED_RADIUS:g} m)')
    if output:
        lines.append(f'output:   {output}')
    lines.append(f'time: {result.seconds:.1f} s'
                 + ('   INTERRUPTED (Ctrl-C): best result so far' if result.interrupted else ''))
    if result.messages:
        lines.append('')
        lines.append('notes:')
        lines += [f'  - {m}' for m in result.messages]
    lines.append('')
    lines.append('stages (seed 3.2 order):')
    for i, s in enumerate(result.stages, 1):
        head = f'  {i}. {s.name:12s} {s.status:11s}'
        if s.status == 'skipped':
            lines.append(f'{head} {s.message}')
            continue
        rms = ', '.join(f'{c} {s.rms_start.get(c, np.nan):.4g} -> {v:.4g} {UNIT[c]}'
                        for c, v in s.rms_end.items())
        lines.append(f'{head} {s.rows} rows, {s.nfev} evaluations, {s.seconds:.1f} s; '
                     f'RMS {rms}')
        lines += textwrap.wrap(f'fitted ({len(s.fitted)}): {" ".join(s.fitted)}', 96,
                               initial_indent=' ' * 7, subsequent_indent=' ' * 9)
        if s.kept:
            lines += textwrap.wrap(f'kept   ({len(s.kept)}): {"; ".join(s.kept)}', 96,
                                   initial_indent=' ' * 7, subsequent_indent=' ' * 9)
        if s.message:
            lines.append(f'       optimiser: {s.message}')
    coefs = changed_coefficients(result)
    if coefs:
        lines.append('')
        lines.append('coefficients (start -> fitted):')
        cells = [f'{n:6s} {a:11.5g} -> {b:11.5g}' for n, a, b in coefs]
        lines += ['  ' + '   '.join(cells[i:i + 2]) for i in range(0, len(cells), 2)]
    table = rms_table(p, data)
    lines.append('')
    lines.append('RMS error (model - measured), mode 111 at the measured inputs:')
    lines.append(f'  {"sweep":58s} {"ch":3s} {"n":>5s} {"RMS":>10s} {"% peak":>7s}')
    for r in table:
        lines.append(f'  {r.sweep[:58]:58s} {r.channel:3s} {r.n:5d} '
                     f'{r.rms:10.4g} {100.0 * r.rel:7.2f}')
    return '\n'.join(lines) + '\n'
