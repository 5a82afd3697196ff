"""THE key table of the .tir reader, writer and `TireParams` (spec §1.4, §2.2, §2.6).

One `Key` row per known .tir key: verbatim upper-case name, canonical section (where the
writer puts it), physical dimension (drives the unit conversion of `units.py`, spec Table
1.4b), default (spec §2.6 with its two exceptions: QSY3 = QSY4 = 0 and QSX4…QSX14 = 0 when
absent), whether that default is non-neutral (bold in §2.6: one warning per file lists those
used), value kind and a short description.

Keys not listed here are kept in `TireParams.extra` and ignored by the model. Defaults are
SI values and are never unit-converted. Keys whose default is only a placeholder (not in
§2.6) say so in the description; `TireParams.defaults_used` tells whether a key was absent.
"""

from typing import NamedTuple

DIMENSIONS = ('none', 'length', 'speed', 'force', 'stiffness', 'damping', 'rot_stiffness',
              'mass', 'inertia', 'accel', 'frequency', 'time', 'pressure', 'angle')


class Key(NamedTuple):
    """One row of the key table."""

    name: str            # verbatim upper-case .tir key
    section: str         # canonical section (writer)
    dimension: str       # one of DIMENSIONS
    default: float | int | str
    non_neutral: bool    # bold default of spec §2.6 (warn when used)
    kind: str            # 'float' | 'int' | 'str'
    description: str


def _rows(section: str, *rows: tuple) -> list[Key]:
    """Build the rows of one section from (name, dimension, default, description[, '!'])."""
    out = []
    for row in rows:
        name, dim, default, desc = row[:4]
        non_neutral = len(row) > 4 and row[4] == '!'
        if isinstance(default, str):
            kind = 'str'
        elif dim == 'int':
            kind, dim = 'int', 'none'
        else:
            kind, default = 'float', float(default)
        out.append(Key(name, section, dim, default, non_neutral, kind, desc))
    return out


def _series(fmt: str, numbers: range, dim: str, default: float, desc: str) -> list[tuple]:
    """Rows for a numbered family of keys (e.g. PEX1…PEX4), all with one default."""
    return [(fmt.format(i), dim, default, desc.format(i)) for i in numbers]


_SCALING_DESC = {
    'LFZO': 'nominal (rated) load', 'LCX': 'Fx shape factor', 'LMUX': 'Fx peak friction',
    'LEX': 'Fx curvature factor', 'LKX': 'Fx slip stiffness', 'LHX': 'Fx horizontal shift',
    'LVX': 'Fx vertical shift', 'LGAX': 'camber for Fx (pac2002 preset only)',
    'LCY': 'Fy shape factor', 'LMUY': 'Fy peak friction', 'LEY': 'Fy curvature factor',
    'LKY': 'Fy cornering stiffness', 'LHY': 'Fy horizontal shift', 'LVY': 'Fy vertical shift',
    'LGAY': 'camber for Fy (pac2002 preset only)', 'LTR': 'peak of pneumatic trail',
    'LRES': 'offset of residual torque', 'LGAZ': 'camber for Mz (pac2002 preset only)',
    'LXAL': 'alpha influence on Fx', 'LYKA': 'kappa influence on Fy',
    'LVYKA': 'kappa induced Fy', 'LS': 'moment arm of Fx',
    'LSGKP': 'relaxation length of Fx', 'LSGAL': 'relaxation length of Fy',
    'LGYR': 'gyroscopic torque (Adams)', 'LMX': 'overturning couple',
    'LVMX': 'Mx vertical shift', 'LMY': 'rolling resistance torque',
    'LKYC': 'camber force stiffness (MF 6.x name, used by MFeval)',
    'LKZC': 'camber torque stiffness (MF 6.x name, used by MFeval)',
    'LMP': 'parking torque (MF 6.x name, used by MFeval)',
    'LCZ': 'vertical stiffness (Adams/Chrono)', 'LKG': 'camber stiffness (Chrono files)',
    'LIP': 'inflation pressure (Chrono files)',
}

_MODEL = _rows(
    'MODEL',
    ('PROPERTY_FILE_FORMAT', 'none', '', "property file format ('PAC2002', 'MF_05', 'USER')"),
    ('FITTYP', 'int', 0, 'Magic Formula version (6, 21 = MF5.2; absent: see params.py)'),
    # [R] below: pinned by test_absent_keys_take_defaults_and_are_listed
    ('USE_MODE', 'int', 4, 'Adams tyre use switch IUSED (§2.5); default 4 [R], not 124'),
    ('TYRESIDE', 'none', 'LEFT', "side the tyre was measured on ('LEFT', 'RIGHT')"),
    ('VXLOW', 'speed', 1.0, 'speed below which forces are scaled down [m/s]'),
    ('LONGVL', 'speed', 16.7, 'measurement (reference) speed [m/s]'),
    ('MFSAFE1', 'none', 0.0, 'MF-Tyre internal check value (placeholder default)'),
    ('MFSAFE2', 'none', 0.0, 'MF-Tyre internal check value (placeholder default)'),
    ('MFSAFE3', 'none', 0.0, 'MF-Tyre internal check value (placeholder default)'),
    ('USER_SUB_ID', 'none', 0.0, 'Adams user subroutine id (placeholder default)'),
    ('N_TIRE_STATES', 'none', 0.0, 'Adams number of tire states (placeholder default)'),
    ('ROAD_INCREMENT', 'length', 0.01, 'road contact increment [m] (placeholder default)'),
    ('ROAD_DIRECTION', 'none', 1.0, 'road direction +-1 (placeholder default)'),
    ('HMAX_LOCAL', 'time', 2.5e-4, 'local integration step [s] (placeholder default)'),
    ('TIME_SWITCH_INTEG', 'time', 0.1, 'integration switch time [s] (placeholder default)'),
)

_HEADER = _rows(
    'MDI_HEADER',
    ('FILE_VERSION', 'none', 3.0, 'TeimOrbit file version (informative)'),
)

_GOODYEAR = _rows(
    'GOODYEAR',
    ('INFLATION_PRESSURE', 'none', 0.0, 'Goodyear test pressure as written, NOT converted '
     '(bar in the known file); the model uses INFLPRES'),
)

_DIMENSION = _rows(
    'DIMENSION',
    ('UNLOADED_RADIUS', 'length', 0.3135, 'free tyre radius R0 [m] (required)'),
    ('WIDTH', 'length', 0.205, 'nominal section width [m]'),
    ('ASPECT_RATIO', 'none', 0.6, 'nominal aspect ratio [-]'),
    ('RIM_RADIUS', 'length', 0.1905, 'nominal rim radius [m]'),
    ('RIM_WIDTH', 'length', 0.152, 'rim width [m]'),
    ('BOTTOMING_RADIUS', 'length', 0.0, 'radius at which the rim hits the road [m] '
     '(placeholder default)'),
)

_OPERATING = _rows(
    'OPERATING_CONDITIONS',
    ('INFLPRES', 'pressure', 220000.0, 'inflation pressure [Pa] (MF 6.x name, MFeval)'),
    ('NOMPRES', 'pressure', 220000.0, 'nominal pressure [Pa] (MF 6.x name, MFeval)'),
)

_PRESSURE_RANGE = _rows(
    'INFLATION_PRESSURE_RANGE',
    ('PRESMIN', 'pressure', 10000.0, 'minimum valid pressure [Pa]'),
    ('PRESMAX', 'pressure', 1e6, 'maximum valid pressure [Pa]'),
)

_TIRE_CONDITIONS = _rows(
    'TIRE_CONDITIONS',
    ('IP', 'pressure', 220000.0, 'inflation pressure [Pa] (Adams/Chrono; MFeval ignores)'),
    ('IP_NOM', 'pressure', 220000.0, 'nominal pressure [Pa] (Adams/Chrono; MFeval ignores)'),
)

_INERTIA = _rows(
    'INERTIA',
    ('MASS', 'mass', 9.3, 'tyre mass [kg] ([INERTIA]/[MASS]; the [UNITS] MASS is a unit)'),
    ('IXX', 'inertia', 0.391, 'tyre inertia about the spin-normal axis [kg m^2]'),
    ('IYY', 'inertia', 0.736, 'tyre inertia about the spin axis [kg m^2]'),
    ('BELT_MASS', 'mass', 7.0, 'belt mass [kg]'),
    ('BELT_IXX', 'inertia', 0.34, 'belt inertia about x [kg m^2]'),
    ('BELT_IYY', 'inertia', 0.6, 'belt inertia about y [kg m^2]'),
    ('GRAVITY', 'accel', -9.81, 'gravity constant [m/s^2]'),
)

_VERTICAL = _rows(
    'VERTICAL',
    ('FNOMIN', 'force', 4000.0, 'nominal wheel load [N] (required)'),
    ('VERTICAL_STIFFNESS', 'stiffness', 200000.0, 'tyre vertical stiffness [N/m]'),
    ('VERTICAL_DAMPING', 'damping', 50.0, 'tyre vertical damping [N s/m]'),
    ('BREFF', 'none', 8.4, 'low load stiffness of effective rolling radius'),
    ('DREFF', 'none', 0.27, 'peak value of effective rolling radius'),
    ('FREFF', 'none', 0.07, 'high load stiffness of effective rolling radius'),
    ('Q_RE0', 'none', 1.0, 'ratio of free radius to nominal R0'),
    ('Q_V1', 'none', 0.0, 'tyre radius increase with speed'),
    ('Q_V2', 'none', 0.0, 'vertical stiffness increase with speed'),
    ('Q_FZ1', 'none', 0.0, 'linear load-deflection term (MFeval derives it, E115; not read)'),
    ('Q_FZ2', 'none', 1e-4, 'quadratic load-deflection term', '!'),
    ('Q_FZ3', 'none', 0.0, 'camber load-deflection term (not read by MFeval)'),
    ('Q_FCX', 'none', 0.0, 'vertical stiffness reduction due to Fx'),
    ('Q_FCY', 'none', 0.0, 'vertical stiffness reduction due to Fy'),
    ('Q_FCY2', 'none', 0.0, 'Fy stiffness reduction, camber dependency (MF 6.2)'),
    ('Q_CAM', 'none', 0.0, 'vertical stiffness change with camber (MF 6.2)'),
    ('Q_CAM1', 'none', 0.0, 'camber load-deflection term 1 (MF 6.2)'),
    ('Q_CAM2', 'none', 0.0, 'camber load-deflection term 2 (MF 6.2)'),
    ('Q_CAM3', 'none', 0.0, 'camber load-deflection term 3 (MF 6.2)'),
    ('Q_FYS1', 'none', 0.0, 'Fy-camber load-deflection term 1 (MF 6.2)'),
    ('Q_FYS2', 'none', 0.0, 'Fy-camber load-deflection term 2 (MF 6.2)'),
    ('Q_FYS3', 'none', 0.0, 'Fy-camber load-deflection term 3 (MF 6.2)'),
    ('PFZ1', 'none', 0.0, 'pressure effect on vertical stiffness'),
    ('BOTTOM_OFFST', 'length', 0.01, 'distance to rim when bottoming starts [m]'),
    ('BOTTOM_STIFF', 'stiffness', 2e6, 'vertical stiffness of bottomed tyre [N/m]'),
    ('QFZ1', 'none', 0.0, 'Adams linear load-deflection term (absent: derive, §4 #17)'),
    ('QFZ2', 'none', 0.0, 'Adams quadratic load-deflection term'),
    ('QFZ3', 'none', 0.0, 'Adams camber load-deflection term'),
    ('QV1', 'none', 0.0, 'Adams radius increase with speed'),
    ('QV2', 'none', 0.0, 'Adams vertical stiffness increase with speed'),
    ('QPFZ1', 'none', 0.0, 'Adams pressure effect on vertical stiffness'),
    ('TIRE_MASS', 'mass', 9.3, 'Adams tyre mass [kg] (never aliased to MASS)'),
    ('DYNAMIC_STIFFNESS', 'none', 0.0, 'Chrono dynamic stiffness rate (not in Table 1.4b)'),
    ('DYNAMIC_DAMPING', 'none', 0.0, 'Chrono dynamic damping (not in Table 1.4b)'),
)

_STRUCTURAL = _rows(
    'STRUCTURAL',
    ('LONGITUDINAL_STIFFNESS', 'stiffness', 300000.0, 'longitudinal carcass stiffness [N/m]',
     '!'),
    ('LATERAL_STIFFNESS', 'stiffness', 100000.0, 'lateral carcass stiffness [N/m]', '!'),
    ('YAW_STIFFNESS', 'rot_stiffness', 5000.0, 'yaw carcass stiffness [N m/rad]'),
    ('FREQ_LONG', 'frequency', 80.0, 'longitudinal belt eigenfrequency [1/s]'),
    ('FREQ_LAT', 'frequency', 40.0, 'lateral belt eigenfrequency [1/s]'),
    ('FREQ_YAW', 'frequency', 50.0, 'yaw belt eigenfrequency [1/s]'),
    ('FREQ_WINDUP', 'frequency', 70.0, 'windup belt eigenfrequency [1/s]'),
    ('DAMP_LONG', 'none', 0.04, 'longitudinal damping ratio'),
    ('DAMP_LAT', 'none', 0.04, 'lateral damping ratio'),
    ('DAMP_YAW', 'none', 0.04, 'yaw damping ratio'),
    ('DAMP_WINDUP', 'none', 0.04, 'windup damping ratio'),
    ('DAMP_RESIDUAL', 'none', 0.002, 'residual damping ratio'),
    ('DAMP_VLOW', 'none', 0.001, 'low-speed damping ratio'),
    *_series('PCFX{}', range(1, 4), 'none', 0.0, 'longitudinal carcass stiffness term {}'),
    *_series('PCFY{}', range(1, 4), 'none', 0.0, 'lateral carcass stiffness term {}'),
)

_CONTACT = _rows(
    'CONTACT_PATCH',
    ('Q_RA1', 'none', 0.5, 'square-root term of contact length (MF 6.x)'),
    ('Q_RA2', 'none', 1.0, 'linear term of contact length (MF 6.x)'),
    ('Q_RB1', 'none', 1.0, 'root term of contact width (MF 6.x)'),
    ('Q_RB2', 'none', -1.0, 'linear term of contact width (MF 6.x)'),
    ('Q_A1', 'none', 0.0, 'square-root term of contact length (5.2; 0 with Q_A2: E113)', '!'),
    ('Q_A2', 'none', 0.0, 'linear term of contact length (5.2; 0 with Q_A1: E113)', '!'),
)

_RANGES = [
    *_rows('LONG_SLIP_RANGE',
           ('KPUMIN', 'none', -1.5, 'minimum valid wheel slip [-]'),
           ('KPUMAX', 'none', 1.5, 'maximum valid wheel slip [-]')),
    *_rows('SLIP_ANGLE_RANGE',
           ('ALPMIN', 'angle', -1.5, 'minimum valid slip angle [rad]'),
           ('ALPMAX', 'angle', 1.5, 'maximum valid slip angle [rad]')),
    *_rows('INCLINATION_ANGLE_RANGE',
           ('CAMMIN', 'angle', -0.175, 'minimum valid camber angle [rad]'),
           ('CAMMAX', 'angle', 0.175, 'maximum valid camber angle [rad]')),
    *_rows('VERTICAL_FORCE_RANGE',
           ('FZMIN', 'force', 100.0, 'minimum allowed wheel load [N]'),
           ('FZMAX', 'force', 10000.0, 'maximum allowed wheel load [N]')),
]

_SCALING = _rows(
    'SCALING_COEFFICIENTS',
    *[(name, 'none', 1.0, f'scale factor of {desc}') for name, desc in _SCALING_DESC.items()],
    ('LMUV', 'none', 0.0, 'slip-speed friction decay (book E7; MFeval hard-wires 0)'),
)

_LONGITUDINAL = _rows(
    'LONGITUDINAL_COEFFICIENTS',
    ('PCX1', 'none', 1.65, 'shape factor Cfx for longitudinal force'),
    ('PDX1', 'none', 1.3, 'longitudinal friction Mux at Fznom'),
    ('PDX2', 'none', -0.15, 'variation of friction Mux with load'),
    ('PDX3', 'none', 0.0, 'variation of friction Mux with camber squared'),
    ('PEX1', 'none', 0.0, 'longitudinal curvature Efx at Fznom'),
    ('PEX2', 'none', 0.0, 'variation of curvature Efx with load'),
    ('PEX3', 'none', 0.0, 'variation of curvature Efx with load squared'),
    ('PEX4', 'none', 0.0, 'factor in curvature Efx while driving'),
    ('PKX1', 'none', 20.0, 'longitudinal slip stiffness Kfx/Fz at Fznom'),
    ('PKX2', 'none', 0.0, 'variation of slip stiffness Kfx/Fz with load'),
    ('PKX3', 'none', 0.0, 'exponent in slip stiffness Kfx/Fz with load'),
    ('PHX1', 'none', 0.0, 'horizontal shift Shx at Fznom'),
    ('PHX2', 'none', 0.0, 'variation of shift Shx with load'),
    ('PVX1', 'none', 0.0, 'vertical shift Svx/Fz at Fznom'),
    ('PVX2', 'none', 0.0, 'variation of shift Svx/Fz with load'),
    *_series('PPX{}', range(1, 5), 'none', 0.0, 'pressure term {} of Fx'),
    ('RBX1', 'none', 20.0, 'slope factor for combined slip Fx reduction'),
    ('RBX2', 'none', 15.0, 'variation of slope Fx reduction with kappa'),
    ('RBX3', 'none', 0.0, 'influence of camber on stiffness for Fx combined'),
    ('RCX1', 'none', 1.0, 'shape factor for combined slip Fx reduction'),
    ('REX1', 'none', 0.0, 'curvature factor of combined Fx'),
    ('REX2', 'none', 0.0, 'curvature factor of combined Fx with load'),
    ('RHX1', 'none', 0.0, 'shift factor for combined slip Fx reduction'),
    ('PTX1', 'none', 0.0, 'relaxation length SigKap0/Fz at Fznom'),
    ('PTX2', 'none', 0.0, 'variation of SigKap0/Fz with load'),
    ('PTX3', 'none', 0.0, 'variation of SigKap0/Fz with exponent of load'),
    ('PTX4', 'none', 0.0, 'low speed damping (Chrono files)'),
)

_OVERTURNING = _rows(
    'OVERTURNING_COEFFICIENTS',
    ('QSX1', 'none', 0.0, 'vertical shift of overturning moment'),
    ('QSX2', 'none', 0.0, 'camber induced overturning couple'),
    ('QSX3', 'none', 0.0, 'Fy induced overturning couple'),
    *_series('QSX{}', range(4, 15), 'none', 0.0,
             'MF 6.x overturning term {} (0 when absent: spec decision §2.6)'),
    ('PPMX1', 'none', 0.0, 'pressure effect on overturning moment'),
    ('QPX1', 'none', 0.0, 'pressure effect on camber overturning (Chrono files)'),
)

_LATERAL = _rows(
    'LATERAL_COEFFICIENTS',
    ('PCY1', 'none', 1.3, 'shape factor Cfy for lateral forces'),
    ('PDY1', 'none', 1.1, 'lateral friction Muy'),
    ('PDY2', 'none', -0.15, 'variation of friction Muy with load'),
    ('PDY3', 'none', 0.0, 'variation of friction Muy with squared camber'),
    ('PEY1', 'none', 0.0, 'lateral curvature Efy at Fznom'),
    ('PEY2', 'none', 0.0, 'variation of curvature Efy with load'),
    ('PEY3', 'none', 0.0, 'zero order camber dependency of curvature Efy'),
    ('PEY4', 'none', 0.0, 'variation of curvature Efy with camber'),
    ('PEY5', 'none', 0.0, 'variation of curvature Efy with camber squared'),
    ('PKY1', 'none', -20.0, 'maximum value of stiffness Kfy/Fznom'),
    ('PKY2', 'none', 1.0, 'load at which Kfy reaches maximum value'),
    ('PKY3', 'none', 0.0, 'variation of Kfy/Fznom with camber'),
    ('PKY4', 'none', 2.0, 'curvature of stiffness Kfy (MF5.2 constant 2)', '!'),
    ('PKY5', 'none', 0.0, 'peak stiffness variation with camber squared'),
    ('PKY6', 'none', -1.0, 'camber stiffness factor (MF 6.x)'),
    ('PKY7', 'none', 0.0, 'load dependency of camber stiffness (MF 6.x)'),
    ('PHY1', 'none', 0.0, 'horizontal shift Shy at Fznom'),
    ('PHY2', 'none', 0.0, 'variation of shift Shy with load'),
    ('PHY3', 'none', 0.0, 'variation of shift Shy with camber'),
    ('PVY1', 'none', 0.0, 'vertical shift in Svy/Fz at Fznom'),
    ('PVY2', 'none', 0.0, 'variation of shift Svy/Fz with load'),
    ('PVY3', 'none', 0.0, 'variation of shift Svy/Fz with camber'),
    ('PVY4', 'none', 0.0, 'variation of shift Svy/Fz with camber and load'),
    *_series('PPY{}', range(1, 6), 'none', 0.0, 'pressure term {} of Fy'),
    ('RBY1', 'none', 10.0, 'slope factor for combined Fy reduction'),
    ('RBY2', 'none', 10.0, 'variation of slope Fy reduction with alpha'),
    ('RBY3', 'none', 0.0, 'shift term for alpha in slope Fy reduction'),
    ('RBY4', 'none', 0.0, 'influence of camber on stiffness of Fy combined'),
    ('RCY1', 'none', 1.0, 'shape factor for combined Fy reduction'),
    ('REY1', 'none', 0.0, 'curvature factor of combined Fy'),
    ('REY2', 'none', 0.0, 'curvature factor of combined Fy with load'),
    ('RHY1', 'none', 0.0, 'shift factor for combined Fy reduction'),
    ('RHY2', 'none', 0.0, 'shift factor for combined Fy reduction with load'),
    ('RVY1', 'none', 0.0, 'kappa induced side force Svyk/Muy*Fz at Fznom'),
    ('RVY2', 'none', 0.0, 'variation of Svyk/Muy*Fz with load'),
    ('RVY3', 'none', 0.0, 'variation of Svyk/Muy*Fz with camber'),
    ('RVY4', 'none', 20.0, 'variation of Svyk/Muy*Fz with alpha', '!'),
    ('RVY5', 'none', 2.0, 'variation of Svyk/Muy*Fz with kappa', '!'),
    ('RVY6', 'none', 10.0, 'variation of Svyk/Muy*Fz with atan(kappa)', '!'),
    ('PTY1', 'none', 0.0, 'peak value of relaxation length SigAlp0/R0'),
    ('PTY2', 'none', 0.0, 'value of Fz/Fznom where SigAlp0 is extreme'),
    ('PTY3', 'none', 0.0, 'artificial damping for low speed (Chrono files)'),
)

_ROLLING = _rows(
    'ROLLING_COEFFICIENTS',
    ('QSY1', 'none', 0.01, 'rolling resistance torque coefficient', '!'),
    ('QSY2', 'none', 0.0, 'rolling resistance torque depending on Fx'),
    ('QSY3', 'none', 0.0, 'rolling resistance depending on speed (0 when absent, §2.6)'),
    ('QSY4', 'none', 0.0, 'rolling resistance depending on speed^4 (0 when absent, §2.6)'),
    ('QSY5', 'none', 0.0, 'rolling resistance depending on camber squared (MF 6.x)'),
    ('QSY6', 'none', 0.0, 'rolling resistance depending on load and camber (MF 6.x)'),
    ('QSY7', 'none', 0.85, 'rolling resistance load exponent (MF 6.x)'),
    ('QSY8', 'none', -0.4, 'rolling resistance pressure exponent (MF 6.x)'),
)

_ALIGNING = _rows(
    'ALIGNING_COEFFICIENTS',
    ('QBZ1', 'none', 10.0, 'trail slope factor for trail Bpt at Fznom'),
    ('QBZ2', 'none', 0.0, 'variation of slope Bpt with load'),
    ('QBZ3', 'none', 0.0, 'variation of slope Bpt with load squared'),
    ('QBZ4', 'none', 0.0, 'variation of slope Bpt with camber'),
    ('QBZ5', 'none', 0.0, 'variation of slope Bpt with absolute camber'),
    ('QBZ9', 'none', 10.0, 'slope factor Br of residual torque Mzr'),
    ('QBZ10', 'none', 0.0, 'slope factor Br of residual torque Mzr (times By Cy)'),
    ('QCZ1', 'none', 1.1, 'shape factor Cpt for pneumatic trail'),
    ('QDZ1', 'none', 0.12, 'peak trail Dpt = Dpt*(Fz/Fznom*R0)'),
    ('QDZ2', 'none', 0.0, 'variation of peak Dpt with load'),
    ('QDZ3', 'none', 0.0, 'variation of peak Dpt with camber'),
    ('QDZ4', 'none', 0.0, 'variation of peak Dpt with camber squared'),
    ('QDZ6', 'none', 0.0, 'peak residual torque Dmr = Dmr/(Fz*R0)'),
    ('QDZ7', 'none', 0.0, 'variation of peak factor Dmr with load'),
    ('QDZ8', 'none', -0.05, 'variation of peak factor Dmr with camber', '!'),
    ('QDZ9', 'none', 0.0, 'variation of peak factor Dmr with camber and load'),
    ('QDZ10', 'none', 0.0, 'variation of peak factor Dmr with camber squared'),
    ('QDZ11', 'none', 0.0, 'variation of Dmr with camber squared and load'),
    ('QEZ1', 'none', 0.0, 'trail curvature Ept at Fznom'),
    ('QEZ2', 'none', 0.0, 'variation of curvature Ept with load'),
    ('QEZ3', 'none', 0.0, 'variation of curvature Ept with load squared'),
    ('QEZ4', 'none', 0.0, 'variation of curvature Ept with sign of alpha-t'),
    ('QEZ5', 'none', 0.0, 'variation of Ept with camber and sign alpha-t'),
    ('QHZ1', 'none', 0.0, 'trail horizontal shift Sht at Fznom'),
    ('QHZ2', 'none', 0.0, 'variation of shift Sht with load'),
    ('QHZ3', 'none', 0.0, 'variation of shift Sht with camber'),
    ('QHZ4', 'none', 0.0, 'variation of shift Sht with camber and load'),
    ('PPZ1', 'none', 0.0, 'pressure effect on pneumatic trail'),
    ('PPZ2', 'none', 0.0, 'pressure effect on residual torque'),
    ('QPZ1', 'none', 0.0, 'pressure effect on peak Dpt (Chrono files)'),
    ('QPZ2', 'none', 0.0, 'pressure effect on peak Dmr (Chrono files)'),
    ('SSZ1', 'none', 0.0, 'nominal value of s/R0: effect of Fx on Mz'),
    ('SSZ2', 'none', 0.0, 'variation of distance s/R0 with Fy/Fznom'),
    ('SSZ3', 'none', 0.0, 'variation of distance s/R0 with camber'),
    ('SSZ4', 'none', 0.0, 'variation of distance s/R0 with load and camber'),
    ('QTZ1', 'none', 0.0, 'gyration torque constant (Adams; not used by MFeval)'),
    ('MBELT', 'mass', 0.0, 'belt mass of the wheel [kg] (Adams gyroscopic term)'),
)

_TURNSLIP = _rows(
    'TURNSLIP_COEFFICIENTS',
    ('PDXP1', 'none', 0.4, 'peak Fx reduction due to spin'),
    ('PDXP2', 'none', 0.0, 'variation of peak Fx reduction due to spin with load'),
    ('PDXP3', 'none', 0.0, 'variation of peak Fx reduction due to spin with slip'),
    ('PKYP1', 'none', 1.0, 'cornering stiffness reduction due to spin'),
    ('PDYP1', 'none', 0.4, 'peak Fy reduction due to spin'),
    ('PDYP2', 'none', 0.0, 'variation of peak Fy reduction due to spin with load'),
    ('PDYP3', 'none', 0.0, 'variation of peak Fy reduction due to spin with alpha'),
    ('PDYP4', 'none', 0.0, 'peak Fy reduction due to square root of spin'),
    ('PHYP1', 'none', 1.0, 'Fy-alpha curve lateral shift limitation'),
    ('PHYP2', 'none', 0.15, 'Fy-alpha curve maximum lateral shift'),
    ('PHYP3', 'none', 0.0, 'Fy-alpha curve maximum lateral shift variation with load'),
    ('PHYP4', 'none', -4.0, 'Fy-alpha curve maximum lateral shift parameter'),
    ('PECP1', 'none', 0.5, 'camber response at zero spin: reduction of Kyg'),
    ('PECP2', 'none', 0.0, 'variation of camber response with load'),
    ('QDTP1', 'none', 10.0, 'pneumatic trail reduction factor due to turn slip'),
    ('QCRP1', 'none', 0.2, 'turning moment at constant turning and zero speed'),
    ('QCRP2', 'none', 0.1, 'turn slip moment (at alpha = 90 deg) parameter'),
    ('QBRP1', 'none', 0.1, 'residual (spin) torque reduction factor due to side slip'),
    ('QDRP1', 'none', 1.0, 'turn slip moment peak magnitude parameter'),
)

#: every known key, in canonical (writer) order
KEYS: tuple[Key, ...] = (
    *_HEADER, *_MODEL, *_DIMENSION, *_OPERATING, *_PRESSURE_RANGE, *_TIRE_CONDITIONS,
    *_INERTIA, *_VERTICAL, *_STRUCTURAL, *_CONTACT, *_RANGES, *_SCALING, *_LONGITUDINAL,
    *_OVERTURNING, *_LATERAL, *_ROLLING, *_ALIGNING, *_TURNSLIP, *_GOODYEAR,
)

#: name -> Key
KEY_BY_NAME: dict[str, Key] = {k.name: k for k in KEYS}

#: the scale factors L* (spec §2.2, §2.6 and the Adams/Chrono extras)
SCALING_NAMES: tuple[str, ...] = tuple(k.name for k in _SCALING)

#: [UNITS] keys (units, not parameters)
UNIT_KEYS: tuple[str, ...] = ('LENGTH', 'FORCE', 'ANGLE', 'MASS', 'TIME', 'PRESSURE')

#: table sections (spec §2.1 item 6): name -> (header written by write_tir, column dimensions)
TABLES: dict[str, tuple[str, tuple[str, str]]] = {
    'SHAPE': ('{radial width}', ('none', 'none')),
    'DEFLECTION_LOAD_CURVE': ('{pen fz}', ('length', 'force')),
    'BOTTOMING_CURVE': ('{pen fz}', ('length', 'force')),
}

#: canonical section order of the writer (tables at the place Adams files have them)
SECTION_ORDER: tuple[str, ...] = (
    'MDI_HEADER', 'UNITS', 'MODEL', 'DIMENSION', 'OPERATING_CONDITIONS',
    'INFLATION_PRESSURE_RANGE', 'TIRE_CONDITIONS', 'INERTIA', 'SHAPE', 'VERTICAL',
    'DEFLECTION_LOAD_CURVE', 'BOTTOMING_CURVE', 'STRUCTURAL', 'CONTACT_PATCH',
    'LONG_SLIP_RANGE', 'SLIP_ANGLE_RANGE', 'INCLINATION_ANGLE_RANGE', 'VERTICAL_FORCE_RANGE',
    'SCALING_COEFFICIENTS', 'LONGITUDINAL_COEFFICIENTS', 'OVERTURNING_COEFFICIENTS',
    'LATERAL_COEFFICIENTS', 'ROLLING_COEFFICIENTS', 'ALIGNING_COEFFICIENTS',
    'TURNSLIP_COEFFICIENTS', 'GOODYEAR',
)

