"""Vehicle description of the closed-loop reference car (``config/vehicle_*.yaml``).

One frozen dataclass, SI units, ISO 8855 axes (x forward, y left, z up).  The YAML keys are
documented in ``config/vehicle_sedan.yaml``; :func:`load_vehicle` reads a path or the name of
a packaged file (``sedan``, ``vehicle_van.yaml``) and checks every value, naming the culprit.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
import os
from pathlib import Path
from typing import Any

from pac2002_ros.errors import ParamError

WHEELS = ('fl', 'fr', 'rl', 'rr')
LAYOUTS = ('FWD', 'RWD', 'AWD')
SIDES = ('left', 'right')
G = 9.81   # [m/s²]


@dataclass(frozen=True)
class Vehicle:
    """Parameters of the reference vehicle (SI).

    Pairs ``(front, rear)`` are per corner of that axle unless the name says per axle.
    """

    name: str
    mass: float                       # total [kg]
    a: float                          # CG to front axle [m]
    h: float                          # CG height [m]
    inertia: tuple[float, float, float]   # Ixx Iyy Izz about the CG, whole car [kg m²]
    wheelbase: float                  # [m]
    track: tuple[float, float]        # front, rear [m]
    unsprung_mass: tuple[float, float]    # per corner [kg]
    wheel_inertia: tuple[float, float]    # spin inertia per wheel [kg m²]
    spring: tuple[float, float]       # per corner [N/m]
    damper: tuple[float, float]       # per corner [N s/m]
    anti_roll: tuple[float, float]    # per axle [N m/rad]
    steering_ratio: float             # [-]
    max_steer: float                  # road wheel [rad]
    layout: str                       # FWD | RWD | AWD
    max_drive_torque: float           # all driven wheels [N m]
    max_brake_torque: float           # all wheels [N m]
    brake_front_share: float          # [-]
    parking_torque: float             # per wheel [N m]
    tire_files: tuple[str, str, str, str]   # per wheel of WHEELS ('' = packaged default)
    sides: tuple[str, str, str, str]

    @property
    def b(self) -> float:
        """CG to rear axle [m]."""
        return self.wheelbase - self.a

    def axle(self, w: str) -> int:
        """0 for a front wheel, 1 for a rear one."""
        return 0 if w[0] == 'f' else 1

    def position(self, w: str) -> tuple[float, float]:
        """Wheel centre (x, y) relative to the CG in the body frame [m]."""
        i = self.axle(w)
        x = self.a if i == 0 else -self.b
        return x, (0.5 if w[1] == 'l' else -0.5) * self.track[i]

    def static_load(self, w: str) -> float:
        """Return the static vertical tire load of wheel `w` on a level road [N]."""
        share = self.b / self.wheelbase if self.axle(w) == 0 else self.a / self.wheelbase
        return 0.5 * self.mass * G * share

    def driven(self, w: str) -> bool:
        """Whether wheel `w` is driven."""
        return self.layout == 'AWD' or (self.layout == 'FWD') == (w[0] == 'f')

    def drive_share(self, w: str) -> float:
        """Share of the total drive torque that wheel `w` gets (open differentials)."""
        n = 4 if self.layout == 'AWD' else 2
        return 1.0 / n if self.driven(w) else 0.0

    def brake_share(self, w: str) -> float:
        """Share of the total service brake torque that wheel `w` gets."""
        f = self.brake_front_share
        return 0.5 * (f if w[0] == 'f' else 1.0 - f)


_POSITIVE = ('mass', 'cg_to_front_axle', 'cg_height', 'wheelbase', 'track_front', 'track_rear')


def _num(name: str, value: Any, lo: float = 0.0, hi: float = math.inf,
         open_lo: bool = True) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ParamError(name, value, 'must be a number')
    v = float(value)
    if not math.isfinite(v) or v < lo or v > hi or (open_lo and v == lo):
        raise ParamError(name, value, f'must be finite and in {"(" if open_lo else "["}'
                         f'{lo:g}, {hi:g}]')
    return v


def _pair(name: str, value: Any, open_lo: bool = True) -> tuple[float, float]:
    if not isinstance(value, list | tuple) or len(value) != 2:
        raise ParamError(name, value, 'must be a list [front, rear]')
    return (_num(f'{name}[0]', value[0], open_lo=open_lo),
            _num(f'{name}[1]', value[1], open_lo=open_lo))


def _section(data: dict, key: str) -> dict:
    sec = data.get(key)
    if not isinstance(sec, dict):
        raise ParamError(key, sec, 'missing section (a mapping)')
    return sec


def vehicle_from_dict(data: dict) -> Vehicle:
    """Build and check a :class:`Vehicle` from the mapping of a vehicle YAML file.

    Parameters
    ----------
    data : dict
        The YAML document (keys of ``config/vehicle_sedan.yaml``).

    Returns
    -------
    Vehicle
        The checked description.

    Raises
    ------
    ParamError
        A missing or invalid value (named).
    """
    if not isinstance(data, dict):
        raise ParamError('vehicle', data, 'must be a mapping')
    for k in _POSITIVE:
        if k not in data:
            raise ParamError(k, None, 'missing')
    L = _num('wheelbase', data['wheelbase'])
    a = _num('cg_to_front_axle', data['cg_to_front_axle'], hi=L)
    inertia = data.get('inertia')
    if not isinstance(inertia, list | tuple) or len(inertia) != 3:
        raise ParamError('inertia', inertia, 'must be a list [Ixx, Iyy, Izz]')
    sus, st = _section(data, 'suspension'), _section(data, 'steering')
    drv, brk, tires = _section(data, 'drive'), _section(data, 'brakes'), _section(data, 'tires')
    layout = drv.get('layout')
    if layout not in LAYOUTS:
        raise ParamError('drive.layout', layout, f'must be one of {LAYOUTS}')
    files, sides = [], []
    for w in WHEELS:
        t = tires.get(w)
        if not isinstance(t, dict):
            raise ParamError(f'tires.{w}', t, 'missing (a mapping with file and side)')
        f, s = t.get('file', ''), t.get('side', 'left' if w[1] == 'l' else 'right')
        if not isinstance(f, str):
            raise ParamError(f'tires.{w}.file', f, 'must be a string')
        if s not in SIDES:
            raise ParamError(f'tires.{w}.side', s, f'must be one of {SIDES}')
        files.append(f)
        sides.append(s)
    mass = _num('mass', data['mass'])
    unsprung = _pair('unsprung_mass', data.get('unsprung_mass'))
    if 2.0 * sum(unsprung) >= mass:
        raise ParamError('unsprung_mass', data.get('unsprung_mass'), 'exceeds the total mass')
    return Vehicle(
        name=str(data.get('name', 'vehicle')), mass=mass, a=a,
        h=_num('cg_height', data['cg_height']),
        inertia=tuple(_num(f'inertia[{i}]', v) for i, v in enumerate(inertia)),
        wheelbase=L,
        track=(_num('track_front', data['track_front']), _num('track_rear', data['track_rear'])),
        unsprung_mass=unsprung,
        wheel_inertia=_pair('wheel_inertia', data.get('wheel_inertia')),
        spring=_pair('suspension.stiffness', sus.get('stiffness')),
        damper=_pair('suspension.damping', sus.get('damping'), open_lo=False),
        anti_roll=_pair('suspension.anti_roll', sus.get('anti_roll', [0.0, 0.0]),
                        open_lo=False),
        steering_ratio=_num('steering.ratio', st.get('ratio')),
        max_steer=_num('steering.max_angle', st.get('max_angle'), hi=1.2),
        layout=layout,
        max_drive_torque=_num('drive.max_torque', drv.get('max_torque')),
        max_brake_torque=_num('brakes.max_torque', brk.get('max_torque')),
        brake_front_share=_num('brakes.front_share', brk.get('front_share'), hi=1.0,
                               open_lo=False),
        parking_torque=_num('brakes.parking_torque', brk.get('parking_torque')),
        tire_files=tuple(files), sides=tuple(sides))


def resolve_vehicle(name: str) -> Path:
    """Return the YAML file named by `name`: a path, or a packaged ``vehicle_<name>.yaml``.

    Parameters
    ----------
    name : str
        A path, ``'sedan'``, ``'van'`` or a packaged file name.

    Returns
    -------
    pathlib.Path
        An existing file.

    Raises
    ------
    ParamError
        When neither a file nor a packaged vehicle has that name.
    """
    from pac2002_ros import resources

    path = Path(os.path.expanduser(name))
    if path.is_file():
        return path
    for cand in (name, f'{name}.yaml', f'vehicle_{name}.yaml'):
        try:
            return resources.config_path(cand)
        except (FileNotFoundError, ValueError):
            continue
    raise ParamError('vehicle', name, 'no such file and no packaged vehicle of that name')


def load_vehicle(name: str = 'sedan') -> Vehicle:
    """Read a vehicle YAML file (a path or a packaged name) and check it.

    Parameters
    ----------
    name : str
        Path or packaged name (default ``'sedan'``).

    Returns
    -------
    Vehicle
        The description.
    """
    try:
        import yaml
    except ImportError as err:   # pragma: no cover - pyyaml comes with the sim extra
        raise ParamError('vehicle', name, "needs PyYAML (pip install 'pac2002_ros[sim]')"
                         ) from err
    path = resolve_vehicle(name)
    with open(path, encoding='utf-8') as f:
        data = yaml.safe_load(f)
    return vehicle_from_dict(data)
