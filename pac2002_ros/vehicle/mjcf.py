"""MuJoCo model of the reference vehicle, generated from a :class:`~.config.Vehicle` (MJCF).

Bodies (x forward, y left, z up; chassis frame origin at the car's CG at static ride height)::

    chassis (free joint; the sprung mass)
      knuckle_W  at the wheel centre: slide joint ``susp_W`` along z (spring + damper),
                 front ones also a hinge ``steer_W`` about z (position actuator)
        wheel_W  hinge ``spin_W`` about y (the spin axis; y points left on every wheel)

No geom collides (contype = conaffinity = 0) and there is no ground: the only road forces
are the tire wrenches the caller puts into ``xfrc_applied`` of the wheel bodies (at their
centres, fixed frame).  The suspension springs are preloaded (``springref``) so that
``qpos = 0`` is the static ride position on a level road.  The integrator is
``implicitfast`` (joint damping and actuator ``kv`` implicit).
"""

from __future__ import annotations

from dataclasses import dataclass

from pac2002_ros.vehicle.config import WHEELS, G, Vehicle

STEER_KP = 2.0e6       # steering position servo [N m/rad] (stiff: ~0.02 mrad per 50 N m)
STEER_ARMATURE = 2.0   # steering system inertia about the kingpin [kg m²]
SUSPENSION_TRAVEL = 0.12   # bump stop, either way from static ride [m]


@dataclass(frozen=True)
class Layout:
    """Geometry the model was built with (what callers need to set up and read it)."""

    wheel_z: tuple[float, ...]        # wheel centre height in the chassis frame, per wheel [m]
    ride_height: float                # chassis origin (CG) height above the road [m]
    spring_preload: tuple[float, ...]   # static spring force per corner [N]
    sprung_mass: float                # [kg]


def _fmt(*values: float) -> str:
    return ' '.join(f'{v:.9g}' for v in values)


def layout(car: Vehicle, loaded_radius: dict[str, float]) -> Layout:
    """Return the static geometry of `car` whose tires sit at `loaded_radius` [m] per wheel."""
    wheel_z = tuple(loaded_radius[w] - car.h for w in WHEELS)
    preload = []
    for w in WHEELS:
        i = car.axle(w)
        preload.append(car.static_load(w) - car.unsprung_mass[i] * G)
    ms = car.mass - 2.0 * sum(car.unsprung_mass)
    return Layout(wheel_z, car.h, tuple(preload), ms)


def build_mjcf(car: Vehicle, loaded_radius: dict[str, float], dt: float,
               wheel_radius: float = 0.34) -> str:
    """Return the MJCF text of `car`.

    Parameters
    ----------
    car : Vehicle
        The description.
    loaded_radius : dict
        Static loaded radius of each wheel's tire [m] (sets the ride height).
    dt : float
        Time step [s] (the tire node's period).
    wheel_radius : float
        Radius of the (visual only) wheel cylinders [m].

    Returns
    -------
    str
        The model; ``mujoco.MjModel.from_xml_string`` builds it.
    """
    lay = layout(car, loaded_radius)
    ms = lay.sprung_mass
    # sprung CG: the car's CG (origin) minus the unsprung masses' moments
    mx = my = mz = 0.0
    Ixx, Iyy, Izz = car.inertia
    for w, zw in zip(WHEELS, lay.wheel_z, strict=True):
        x, y = car.position(w)
        mu = car.unsprung_mass[car.axle(w)]
        mx, my, mz = mx + mu * x, my + mu * y, mz + mu * zw
        Ixx -= mu * (y * y + zw * zw)     # parallel axes about the car's CG
        Iyy -= mu * (x * x + zw * zw)
        Izz -= mu * (x * x + y * y)
    cs = (-mx / ms, -my / ms, -mz / ms)   # sprung CG so that the total CG is the origin
    Ixx -= ms * (cs[1] ** 2 + cs[2] ** 2)
    Iyy -= ms * (cs[0] ** 2 + cs[2] ** 2)
    Izz -= ms * (cs[0] ** 2 + cs[1] ** 2)
    if min(Ixx, Iyy, Izz) <= 0.0:
        raise ValueError(f'{car.name}: inertia too small for the unsprung masses and the CG')
    corners = []
    for w, zw, pre in zip(WHEELS, lay.wheel_z, lay.spring_preload, strict=True):
        i = car.axle(w)
        x, y = car.position(w)
        k, c = car.spring[i], car.damper[i]
        mu, Iw = car.unsprung_mass[i], car.wheel_inertia[i]
        steer = ''
        if i == 0:
            steer = (f'<joint name="steer_{w}" type="hinge" axis="0 0 1" '
                     f'armature="{STEER_ARMATURE:g}" limited="true" '
                     f'range="{_fmt(-car.max_steer, car.max_steer)}"/>')
        corners.append(f"""
      <body name="knuckle_{w}" pos="{_fmt(x, y, zw)}">
        <joint name="susp_{w}" type="slide" axis="0 0 1" stiffness="{k:.9g}"
               springref="{-pre / k:.9g}" damping="{c:.9g}" limited="true"
               range="{_fmt(-SUSPENSION_TRAVEL, SUSPENSION_TRAVEL)}"/>
        {steer}
        <inertial pos="0 0 0" mass="{0.5 * mu:.9g}" diaginertia="0.2 0.2 0.2"/>
        <body name="wheel_{w}" pos="0 0 0">
          <joint name="spin_{w}" type="hinge" axis="0 1 0"/>
          <inertial pos="0 0 0" mass="{0.5 * mu:.9g}"
                    diaginertia="{_fmt(0.6 * Iw, Iw, 0.6 * Iw)}"/>
          <geom type="cylinder" size="{_fmt(wheel_radius, 0.11)}" euler="90 0 0"
                contype="0" conaffinity="0" mass="0" rgba="0.1 0.1 0.1 1"/>
        </body>
      </body>""")
    steer_act = '\n'.join(
        f'    <position name="steer_{w}" joint="steer_{w}" kp="{STEER_KP:g}" '
        f'kv="{2.0 * (STEER_KP * STEER_ARMATURE) ** 0.5:.9g}" ctrllimited="true" '
        f'ctrlrange="{_fmt(-car.max_steer, car.max_steer)}"/>'
        for w in WHEELS if car.axle(w) == 0)
    L, t = car.wheelbase, max(car.track)
    return f"""<mujoco model="{car.name}">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{dt:.9g}" gravity="0 0 {-G:g}" integrator="implicitfast"/>
  <worldbody>
    <body name="chassis" pos="0 0 {lay.ride_height:.9g}">
      <freejoint name="chassis"/>
      <inertial pos="{_fmt(*cs)}" mass="{ms:.9g}" diaginertia="{_fmt(Ixx, Iyy, Izz)}"/>
      <geom type="box" size="{_fmt(0.5 * L + 0.8, 0.5 * t, 0.25)}" pos="0 0 0.1"
            contype="0" conaffinity="0" mass="0" rgba="0.6 0.6 0.7 0.5"/>{''.join(corners)}
    </body>
  </worldbody>
  <actuator>
{steer_act}
  </actuator>
</mujoco>
"""
