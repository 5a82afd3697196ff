"""Parameter identification from measurements (seed §3.2); scipy is imported only by `fit`.

Typical use::

    from pac2002_ros.fit import fit, read_measurements, format_report
    from pac2002_ros.model.params import read_tir, write_tir

    data = read_measurements('meas.csv')
    result = fit(data, read_tir('start.tir'), start='generic')
    write_tir(result.params, 'fitted.tir')
    print(format_report(result, data))

Modules: `data` (CSV format, sweep classification), `program` (seed Tables 1 and 2 as data,
synthetic data), `stages` (what each stage fits, bounds, order), `residuals` (model minus
data through `steady_state.evaluate`), `generic` (generic start coefficients), `identify`
(the driver), `report` (RMS tables and text).
"""

from pac2002_ros.fit.data import (
    CHANNELS,
    INPUTS,
    Measurements,
    make_measurements,
    read_measurements,
    write_measurements,
)
from pac2002_ros.fit.generic import generic_start
from pac2002_ros.fit.identify import FitResult, StageResult, fit
from pac2002_ros.fit.program import PROGRAMS, generate
from pac2002_ros.fit.report import format_report, rms_table
from pac2002_ros.fit.stages import STAGES

__all__ = [
    'CHANNELS', 'INPUTS', 'PROGRAMS', 'STAGES', 'FitResult', 'Measurements', 'StageResult',
    'fit', 'format_report', 'generate', 'generic_start', 'make_measurements',
    'read_measurements', 'rms_table', 'write_measurements',
]
