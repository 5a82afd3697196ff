"""Transient tyre models stepped at a fixed rate (spec §5): one interface, chosen by name.

>>> model = make_model('contact_mass', read_tir('tyre.tir'), n_wheels=4, turn_slip=True)
>>> out = model.step(1e-3, WheelState(Vx, Vy, omega, yaw_rate, gamma, Fz))   # (4,) arrays

``MODELS`` maps the names shared by node, CLI and tests to the classes (scipy's ``METHODS``).
"""

from __future__ import annotations

import inspect

from pac2002_ros.errors import ModelInputError
from pac2002_ros.model.transient.base import TireForces, TireLaw, TransientModel, WheelState
from pac2002_ros.model.transient.contact_mass import ContactMass
from pac2002_ros.model.transient.steady import SteadyState
from pac2002_ros.model.transient.stretched_string import StretchedString

MODELS: dict[str, type[TransientModel]] = {
    cls.name: cls for cls in (SteadyState, StretchedString, ContactMass)}
"""Model name -> class; each name is spelled once, as the class's ``name``."""


def make_model(name: str, params, n_wheels: int = 1, turn_slip: bool = False,
               preset: str = 'mfeval', **options) -> TransientModel:
    """Build the model ``name`` of :data:`MODELS` for ``n_wheels`` wheels.

    Parameters
    ----------
    name : str
        'steady_state', 'stretched_string' or 'contact_mass'.
    params : TireParams or sequence of TireParams
        One parameter set for all wheels or one per wheel.
    n_wheels : int
        Number of wheels stepped together.
    turn_slip : bool
        Turn slip, spin and parking torque (also on for a file with USE_MODE = ±25).
    preset : str
        'mfeval' or 'pac2002' (spec §4).
    **options
        Model options: ``low_speed_damping`` (stretched_string, E128), ``damping_ratio``
        (contact_mass), ``law`` (steady-state law, tests).

    Returns
    -------
    TransientModel
        The model, all states zero.
    """
    try:
        cls = MODELS[name]
    except (KeyError, TypeError):
        raise ModelInputError(f'unknown model {name!r}; choose one of {sorted(MODELS)}') from None
    known = _options(cls)
    unknown = sorted(set(options) - known)
    if unknown:
        raise ModelInputError(f'model {name!r}: unknown option(s) {unknown}; '
                              f'choose from {sorted(known)}')
    return cls(params, n_wheels, turn_slip, preset, **options)


def _options(cls: type[TransientModel]) -> set[str]:
    """Keyword-only options of the model class ``cls`` (``law``, ``damping_ratio``, ...)."""
    sig = inspect.signature(cls.__init__)
    return {n for n, p in sig.parameters.items() if p.kind is inspect.Parameter.KEYWORD_ONLY}


def model_for_use_mode(use_mode: int) -> str:
    """Model name selected by a file USE_MODE (spec §2.5, §5).

    11-14: stretched string, 21-25: contact mass, anything else: steady state.
    """
    tens = abs(int(use_mode)) // 10 % 10
    return {1: StretchedString.name, 2: ContactMass.name}.get(tens, SteadyState.name)


__all__ = ['MODELS', 'ContactMass', 'SteadyState', 'StretchedString', 'TireForces', 'TireLaw',
           'TransientModel', 'WheelState', 'make_model', 'model_for_use_mode']
