"""Transient tyre models stepped at a fixed rate (spec §5): one interface, chosen by name.

>>> model = make_model('contact_mass', read_tir('tyre.tir'), n_wheels=4, turn_slip=True)
>>> out = model.step(1e-3, WheelState(Vx, Vy, omega, yaw_rate, gamma, Fz))   # (4,) arrays

``MODELS`` maps the names shared by node, CLI and tests to the classes (scipy's ``METHODS``).
"""

from __future__ import annotations

from pac2002_ros.errors import ModelInputError
from pac2002_ros.model.transient.base import TireForces, TireLaw, TransientModel, WheelState
from pac2002_ros.model.transient.contact_mass import ContactMass
from pac2002_ros.model.transient.steady import SteadyState
from pac2002_ros.model.transient.stretched_string import StretchedString

MODELS: dict[str, type[TransientModel]] = {
    'steady_state': SteadyState,
    'stretched_string': StretchedString,
    'contact_mass': ContactMass,
}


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
    try:
        return cls(params, n_wheels, turn_slip, preset, **options)
    except TypeError as err:
        raise ModelInputError(f'model {name!r}: {err}') from None


def model_for_use_mode(use_mode: int) -> str:
    """Model name selected by a file USE_MODE (spec §2.5, §5).

    11-14: stretched string, 21-25: contact mass, anything else: steady state.
    """
    tens = abs(int(use_mode)) // 10 % 10
    return {1: 'stretched_string', 2: 'contact_mass'}.get(tens, 'steady_state')


__all__ = ['MODELS', 'ContactMass', 'SteadyState', 'StretchedString', 'TireForces', 'TireLaw',
           'TransientModel', 'WheelState', 'make_model', 'model_for_use_mode']
