"""Generic start coefficients for a passenger-car or a truck tire [R].

These are round numbers chosen from physical reasoning about what PAC2002 coefficients mean,
not copied from any tire file. The Magic Formula coefficients are dimensionless (forces are
normalised by Fz or Fz0 = LFZO*FNOMIN, lengths by R0), so "scaled to the template's FNOMIN"
means: the template keeps its FNOMIN, UNLOADED_RADIUS, vertical and range data, and these
normalised coefficients then give forces proportional to that FNOMIN.

Reasoning behind the numbers (ISO-W signs):

* friction: dry-road peak friction about 1.2 (longitudinal) and 1.0 (lateral) for a car,
  0.9 / 0.8 for a truck; friction falls with load (PDX2, PDY2 = -0.1);
* shape factors: a peaked longitudinal curve (C = 1.6), a flatter lateral one (C = 1.3 car,
  1.4 truck), trail C about 1.2; curvature E slightly positive for Fx, negative for Fy and trail;
* slip stiffness about 20 Fz for a car and 12 Fz for a truck; cornering stiffness reaches its
  maximum about 18 Fz0 (car) near 2 Fz0, 12 Fz0 (truck) near 3.5 Fz0, negative in ISO-W;
* pneumatic trail at small slip about 0.1 R0 (car) / 0.08 R0 (truck), i.e. 3 to 4 cm; trail
  and residual-torque slope factors about 10;
* combined-slip weighting: slope factors 8 to 12 with shape 1 (a cosine-like reduction);
  kappa-induced side force starts at zero with a typical shape (RVY4 = 10, RVY5 = 1.9,
  RVY6 = 10);
* all shifts, camber, pressure and load-squared terms zero; rolling resistance 1 % of Fz R0;
* every scale factor L* = 1 (a fresh fit has no user scaling).

[R] pinned by test_plausible_magnitudes.
"""

import dataclasses
import logging
from typing import Any

from pac2002_ros.model.params import parse_tir

# [R] below: pinned by test_kind_by_nominal_load
TRUCK_FNOMIN = 8000.0   # templates with FNOMIN >= this [N] start from the truck set [R]

_ZERO = (
    'PDX3 PEX2 PEX3 PEX4 PKX2 PKX3 PHX1 PHX2 PVX1 PVX2 PPX1 PPX2 PPX3 PPX4 RBX3 REX1 REX2 RHX1 '
    'QSX1 QSX2 QSX3 PDY3 PEY2 PEY3 PEY4 PEY5 PKY3 PKY5 PHY1 PHY2 PHY3 PVY1 PVY2 PVY3 PVY4 '
    'PPY1 PPY2 PPY3 PPY4 RBY3 RBY4 REY1 REY2 RHY1 RHY2 RVY1 RVY2 RVY3 QSY2 QSY3 QSY4 '
    'QBZ2 QBZ3 QBZ4 QBZ5 QBZ10 QDZ2 QDZ3 QDZ4 QDZ6 QDZ7 QDZ8 QDZ9 QDZ10 QDZ11 QEZ2 QEZ3 '
    'QEZ4 QEZ5 QHZ1 QHZ2 QHZ3 QHZ4 PPZ1 PPZ2 SSZ1 SSZ2 SSZ3 SSZ4'
).split()

_COMMON = {
    'PCX1': 1.6, 'PDX2': -0.1, 'PEX1': 0.2,
    'RBX2': 10.0, 'RCX1': 1.0,
    'PDY2': -0.1, 'PEY1': -0.5, 'PKY4': 2.0,
    'RBY2': 8.0, 'RCY1': 1.0, 'RVY4': 10.0, 'RVY5': 1.9, 'RVY6': 10.0,
    'QSY1': 0.01, 'QCZ1': 1.2, 'QEZ1': -0.5,
}

GENERIC: dict[str, dict[str, float]] = {
    'car': {**_COMMON, 'PDX1': 1.2, 'PKX1': 20.0, 'RBX1': 12.0, 'PCY1': 1.3, 'PDY1': 1.0,
            'PKY1': -18.0, 'PKY2': 2.0, 'RBY1': 8.0, 'QBZ1': 10.0, 'QBZ9': 10.0,
            'QDZ1': 0.10},
    'truck': {**_COMMON, 'PDX1': 0.9, 'PKX1': 12.0, 'RBX1': 10.0, 'PCY1': 1.4, 'PDY1': 0.8,
              'PKY1': -12.0, 'PKY2': 3.5, 'RBY1': 8.0, 'QBZ1': 8.0, 'QBZ9': 8.0,
              'QDZ1': 0.08},
}

KINDS = ('auto', 'car', 'truck')


def generic_kind(template: Any) -> str:
    """'truck' when the template's FNOMIN >= TRUCK_FNOMIN, else 'car'."""
    return 'truck' if float(template.FNOMIN) >= TRUCK_FNOMIN else 'car'


def generic_values(template: Any, kind: str = 'auto') -> dict[str, float]:
    """Return the generic steady-state coefficients and unit scale factors for a template.

    Parameters
    ----------
    template : TireParams
        Supplies FNOMIN (for 'auto') and the list of scale-factor fields.
    kind : str, optional
        'auto' (by FNOMIN), 'car' or 'truck'.

    Returns
    -------
    dict of str to float
        Coefficient name -> value, for `dataclasses.replace`.
    """
    if kind not in KINDS:
        raise ValueError(f'generic kind must be one of {", ".join(KINDS)}, got {kind!r}')
    kind = generic_kind(template) if kind == 'auto' else kind
    values = dict.fromkeys(_ZERO, 0.0)
    values.update(GENERIC[kind])
    names = {f.name for f in dataclasses.fields(template)}
    try:
        from pac2002_ros.model.params import SCALING_NAMES
    except ImportError:            # keep generic usable with a partial model package
        SCALING_NAMES = ()
    values.update({n: 1.0 for n in SCALING_NAMES if n in names})
    return {k: v for k, v in values.items() if k in names}


def generic_start(template: Any, kind: str = 'auto') -> Any:
    """Return the template with its steady-state coefficients replaced by the generic set.

    Dimensions, FNOMIN, vertical data, ranges, relaxation lengths and turn-slip coefficients
    stay from the template.

    Parameters
    ----------
    template : TireParams
        The template tire.
    kind : str, optional
        'auto', 'car' or 'truck'.

    Returns
    -------
    TireParams
        The generic start.
    """
    return dataclasses.replace(template, **generic_values(template, kind))


def dimensions_template(params: Any) -> Any:
    """Return a template with only the size, FNOMIN and LONGVL of ``params``.

    What one knows of a tyre before measuring it; every coefficient is a reader default, so a
    fit from it with ``start='generic'`` uses nothing else of ``params``.

    Parameters
    ----------
    params : TireParams
        The tyre whose UNLOADED_RADIUS, WIDTH, FNOMIN and LONGVL are kept.

    Returns
    -------
    TireParams
        The template (the reader's default warnings are not logged).
    """
    text = (f"[MODEL]\nPROPERTY_FILE_FORMAT = 'PAC2002'\nFITTYP = 6\n"
            f'LONGVL = {params.LONGVL!r}\n[DIMENSION]\n'
            f'UNLOADED_RADIUS = {params.UNLOADED_RADIUS!r}\nWIDTH = {params.WIDTH!r}\n'
            f'[VERTICAL]\nFNOMIN = {params.FNOMIN!r}\n')
    reader = logging.getLogger('pac2002_ros.model.params')
    level = reader.level
    reader.setLevel(logging.ERROR)
    try:
        return parse_tir(text, '<dimensions template>')
    finally:
        reader.setLevel(level)
