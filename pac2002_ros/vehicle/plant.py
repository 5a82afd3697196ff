"""The MuJoCo vehicle as a plant: controls in, wheel odometry out, tire wrenches applied.

:class:`Plant` owns ``mujoco.MjModel``/``MjData`` built from :func:`.mjcf.build_mjcf`.  Per
step the loop (loop.py) reads :meth:`Plant.odometry` (what a simulator publishes as
``W/odom``: wheel-centre pose, y axis = spin axis, twist in the wheel body's own axes), gets
the tire wrenches (road on wheel, at the wheel centre, fixed frame), :meth:`Plant.apply` them
with the driver's controls and calls :meth:`Plant.step`.

Actuation (all generalized forces, recomputed every step):

* drive torque on the driven wheels' spin joints (open differentials: equal shares);
* service brakes: a torque ``-T·ω/max(|ω|, BRAKE_OMEGA)`` per wheel (brake balance of the
  description) [R: a Coulomb brake smoothed below BRAKE_OMEGA; pinned by test_mu_split];
* parking brake: each wheel locked to its angle at engagement by a stiff torsional spring
  and damper, saturated at the description's holding torque (a static brake: no creep while
  the torque is below the limit; test_grade_creep);
* anti-roll bars: equal and opposite forces ``k·(z_left - z_right)`` on an axle's slide
  joints, ``k = K_roll / track²``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from pac2002_ros.vehicle.config import WHEELS, G, Vehicle
from pac2002_ros.vehicle.mjcf import build_mjcf

BRAKE_OMEGA = 1.0          # smoothing of the service brake's sign near standstill [rad/s]
PARK_STIFFNESS = 2.0e4     # parking brake lock spring [N m/rad]
PARK_DAMPING = 300.0       # parking brake lock damper [N m s/rad]


def _mujoco():
    """Import mujoco or raise ImportError with the install hint."""
    try:
        import mujoco
    except ImportError as err:
        raise ImportError("vehicle simulation needs MuJoCo: pip install 'pac2002_ros[sim]'"
                          ) from err
    return mujoco


class WheelOdom(NamedTuple):
    """One wheel's ``nav_msgs/Odometry`` content (fixed frame; ROS quaternion order)."""

    position: tuple[float, float, float]            # wheel centre [m]
    orientation: tuple[float, float, float, float]  # x y z w; y axis = spin axis
    linear: tuple[float, float, float]              # wheel body axes [m/s]
    angular: tuple[float, float, float]             # wheel body axes [rad/s]


class VehicleState(NamedTuple):
    """Chassis motion in the horizontal heading frame (ISO 8855 intermediate axes)."""

    t: float          # [s]
    x: float          # CG [m]
    y: float
    yaw: float        # [rad]
    speed: float      # forward velocity of the CG [m/s]
    vy: float         # lateral velocity of the CG [m/s]
    yaw_rate: float   # [rad/s]
    ax: float         # [m/s²] (finite difference of the CG velocity)
    ay: float         # [m/s²]
    steer: float      # mean front road-wheel angle (measured) [rad]


class Plant:
    """The vehicle in MuJoCo.

    Parameters
    ----------
    car : Vehicle
        The description.
    loaded_radius : dict
        Static loaded radius per wheel [m] (tire deflection at the static load).
    dt : float
        Time step [s].
    grade : float
        Road grade (rise over run, + = the car faces uphill) [-]; tilts gravity.
    """

    def __init__(self, car: Vehicle, loaded_radius: dict[str, float], dt: float,
                 grade: float = 0.0) -> None:
        mj = _mujoco()
        self.mj = mj
        self.car = car
        self.dt = dt
        self.xml = build_mjcf(car, loaded_radius, dt)
        self.model = m = mj.MjModel.from_xml_string(self.xml)
        self.data = mj.MjData(m)
        th = math.atan(grade)
        m.opt.gravity[:] = (-G * math.sin(th), 0.0, -G * math.cos(th))
        body = lambda n: mj.mj_name2id(m, mj.mjtObj.mjOBJ_BODY, n)   # noqa: E731
        joint = lambda n: mj.mj_name2id(m, mj.mjtObj.mjOBJ_JOINT, n)  # noqa: E731
        self._chassis = body('chassis')
        self._wheel = [body(f'wheel_{w}') for w in WHEELS]
        self._spin_dof = [int(m.jnt_dofadr[joint(f'spin_{w}')]) for w in WHEELS]
        self._spin_qpos = [int(m.jnt_qposadr[joint(f'spin_{w}')]) for w in WHEELS]
        self._susp_dof = [int(m.jnt_dofadr[joint(f'susp_{w}')]) for w in WHEELS]
        self._susp_qpos = [int(m.jnt_qposadr[joint(f'susp_{w}')]) for w in WHEELS]
        self._steer_qpos = [int(m.jnt_qposadr[joint(f'steer_{w}')]) for w in ('fl', 'fr')]
        self._arb = [car.anti_roll[i] / car.track[i] ** 2 for i in (0, 1)]
        self._drive = [car.drive_share(w) for w in WHEELS]
        self._brake = [car.brake_share(w) for w in WHEELS]
        self._lock: list[float] | None = None
        self._vel = np.zeros(6)
        self._v_prev: tuple[float, float] | None = None
        self._acc = (0.0, 0.0)
        self.steer_cmd = 0.0
        self.drive_torque = 0.0
        self.brake_torque = 0.0
        self.parking = False

    @property
    def t(self) -> float:
        """Simulation time [s]."""
        return float(self.data.time)

    def reset(self, speed: float = 0.0, rolling_radius: float = 0.32) -> None:
        """Put the car at static ride height, moving straight along +x at `speed` [m/s].

        Parameters
        ----------
        speed : float
            Initial forward speed [m/s].
        rolling_radius : float
            Effective rolling radius for the initial wheel spin speed/radius [m].
        """
        mj, m, d = self.mj, self.model, self.data
        mj.mj_resetData(m, d)
        d.qvel[0] = speed
        for dof in self._spin_dof:
            d.qvel[dof] = speed / rolling_radius
        mj.mj_forward(m, d)
        self._v_prev = None
        self._lock = None

    # ------------------------------------------------------------------ outputs

    def odometry(self) -> list[WheelOdom]:
        """Every wheel's pose and body-axes twist (``W/odom`` content), in WHEELS order."""
        mj, m, d, v = self.mj, self.model, self.data, self._vel
        out = []
        for b in self._wheel:
            mj.mj_objectVelocity(m, d, mj.mjtObj.mjOBJ_XBODY, b, v, 1)
            p, q = d.xpos[b], d.xquat[b]
            out.append(WheelOdom((float(p[0]), float(p[1]), float(p[2])),
                                 (float(q[1]), float(q[2]), float(q[3]), float(q[0])),
                                 (float(v[3]), float(v[4]), float(v[5])),
                                 (float(v[0]), float(v[1]), float(v[2]))))
        return out

    def state(self) -> VehicleState:
        """Chassis position, heading, speeds and accelerations (heading frame)."""
        d = self.data
        x, y = float(d.qpos[0]), float(d.qpos[1])
        qw, qx, qy, qz = (float(v) for v in d.qpos[3:7])
        yaw = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
        c, s = math.cos(yaw), math.sin(yaw)
        vx, vy = float(d.qvel[0]), float(d.qvel[1])
        # body angular velocity (free joint: local axes) -> world z
        R = d.xmat[self._chassis].reshape(3, 3)
        yaw_rate = float(R[2] @ d.qvel[3:6])
        ax, ay = self._acc
        return VehicleState(self.t, x, y, yaw, c * vx + s * vy, -s * vx + c * vy, yaw_rate,
                            c * ax + s * ay, -s * ax + c * ay, self.steer())

    def steer(self) -> float:
        """Mean front road-wheel angle [rad] (joint positions, not the command)."""
        q = self.data.qpos
        return 0.5 * float(q[self._steer_qpos[0]] + q[self._steer_qpos[1]])

    def spin_rates(self) -> list[float]:
        """Wheel spin rates about their axles [rad/s]."""
        return [float(self.data.qvel[i]) for i in self._spin_dof]

    # ------------------------------------------------------------------ inputs

    def apply(self, wrenches) -> None:
        """Set every wheel's tire wrench (Fx Fy Fz Mx My Mz, fixed frame, at the wheel centre).

        Parameters
        ----------
        wrenches : sequence of 6-sequences
            Per wheel in WHEELS order [N], [N m].
        """
        xf = self.data.xfrc_applied
        for b, wr in zip(self._wheel, wrenches, strict=True):
            xf[b, :] = wr

    def _generalized_forces(self) -> None:
        d = self.data
        q, qd, f = d.qpos, d.qvel, d.qfrc_applied
        f[:] = 0.0
        Tb = max(self.brake_torque, 0.0)
        Td = min(max(self.drive_torque, -self.car.max_drive_torque), self.car.max_drive_torque)
        if self.parking and self._lock is None:
            self._lock = [float(q[i]) for i in self._spin_qpos]
        elif not self.parking:
            self._lock = None
        lim = self.car.parking_torque
        for j, (dof, qa) in enumerate(zip(self._spin_dof, self._spin_qpos, strict=True)):
            om = float(qd[dof])
            tau = Td * self._drive[j] - Tb * self._brake[j] * om / max(abs(om), BRAKE_OMEGA)
            if self._lock is not None:
                hold = -PARK_STIFFNESS * (float(q[qa]) - self._lock[j]) - PARK_DAMPING * om
                tau += min(max(hold, -lim), lim)
            f[dof] = tau
        for axle, (jl, jr) in enumerate(((0, 1), (2, 3))):
            dz = float(q[self._susp_qpos[jl]] - q[self._susp_qpos[jr]])
            f[self._susp_dof[jl]] -= self._arb[axle] * dz
            f[self._susp_dof[jr]] += self._arb[axle] * dz
        d.ctrl[:] = self.steer_cmd

    def step(self) -> None:
        """Advance one time step with the current controls and the applied wrenches."""
        self._generalized_forces()
        self.mj.mj_step(self.model, self.data)
        v = (float(self.data.qvel[0]), float(self.data.qvel[1]))
        if self._v_prev is not None:
            self._acc = ((v[0] - self._v_prev[0]) / self.dt, (v[1] - self._v_prev[1]) / self.dt)
        self._v_prev = v
