"""The ROS-free wheel pipeline (wheels.TireWheels) that the node and the in-process tires share.

Expected values are worked by hand in each test: the pose of an upright or cambered wheel
(Rl = h/cos γ, ρ = R0 - Rl, ρ̇ = -v_z), the linear vertical law of a tire with Q_FZ2 = PFZ1 = 0
(Fz = VERTICAL_STIFFNESS·ρ·E116 + VERTICAL_DAMPING·ρ̇), and the rotation of a wrench about z
plus r × F. The model is a recording double where the test needs to know what the model saw.
"""

import dataclasses
import math

import numpy as np
import pytest

from pac2002_ros import resources
from pac2002_ros.errors import ModelInputError
from pac2002_ros.model import read_tir
from pac2002_ros.model.side import MirroredModel
from pac2002_ros.model.transient import TireForces
from pac2002_ros.wheel_inputs import MAX_SPEED, OUT_OF_RANGE
from pac2002_ros.wheels import (
    BAD_POSE,
    TireWheels,
    WheelSetup,
    build_model,
    to_wheel_center,
)

R0 = 0.344
K = 210000.0          # VERTICAL_STIFFNESS of the packaged tire [N/m]
C = 50.0              # VERTICAL_DAMPING [N s/m]
FNOMIN = 4850.0


@pytest.fixture(scope='module')
def tire():
    P = read_tir(resources.default_tir_path())
    assert (P.UNLOADED_RADIUS, P.VERTICAL_STIFFNESS, P.VERTICAL_DAMPING, P.FNOMIN) == (
        R0, K, C, FNOMIN)
    assert P.RIM_RADIUS + P.BOTTOM_OFFST < R0 - 0.05    # no rim contact for ρ <= 0.05 m
    assert P.DEFLECTION_LOAD_CURVE == ()
    assert P.BOTTOMING_CURVE == ()
    # the linear law: Q_FZ1 = K·R0/FNOMIN (E115 with Q_FZ2 = 0), no pressure term (PFZ1 = 0)
    return dataclasses.replace(P, Q_FZ2=0.0, PFZ1=0.0, Q_V2=0.0, Q_FCX=0.0, Q_FCY=0.0)


def qz(psi):
    return (0.0, 0.0, math.sin(psi / 2.0), math.cos(psi / 2.0))


def qzx(psi, g):
    """Rz(psi)·Rx(g) as a quaternion (x, y, z, w): heading psi, camber g (spec §1.1 sign)."""
    cz, sz, cx, sx = math.cos(psi / 2), math.sin(psi / 2), math.cos(g / 2), math.sin(g / 2)
    return (cz * sx, sz * sx, sz * cx, cz * cx)


class Odom:
    def __init__(self, position, orientation, linear=(0.0, 0.0, 0.0),
                 angular=(0.0, 0.0, 0.0)):
        self.position, self.orientation = position, orientation
        self.linear, self.angular = linear, angular


class Recorder:
    """A model double: records the inputs of every step, returns the rows it is given."""

    def __init__(self, n, rows=None):
        self.n = n
        self.rows = rows or [tuple(float(10 * i + k) for k in range(13)) for i in range(n)]
        self.seen = []
        self.params = {}

    def step_rows(self, dt, wheel):
        self.seen.append((dt, [list(col) for col in wheel]))
        return list(self.rows)

    def set_params(self, i, P):
        self.params[i] = P

    def reset(self, mask=None):
        pass


def hub_setup(params, n=1, **kw):
    return WheelSetup(tuple([params] * n), ('hub',) * n, ('deflection',) * n, **kw)


# ----------------------------------------------------------------- stage 1: odometry

def test_upright_wheel_inputs_by_hand(tire):
    w = TireWheels(Recorder(1), hub_setup(tire, road_height=0.1))
    h, psi, V, beta, vz, Om, r = 0.42, 0.7, 12.0, 0.05, -0.2, 35.0, 0.3
    lin = (V * math.cos(beta), V * math.sin(beta), vz)   # body axes = wheel-plane axes here
    assert w.take_odom(0, (1.0, 2.0, h), qz(psi), lin, (0.0, Om, r), 7) is None
    inp = w.inputs
    assert inp.Vx[0] == pytest.approx(V * math.cos(beta), abs=1e-12)
    assert inp.Vy[0] == pytest.approx(V * math.sin(beta), abs=1e-12)
    assert inp.omega[0] == pytest.approx(Om, abs=1e-12)
    assert inp.yaw_rate[0] == pytest.approx(r, abs=1e-12)
    assert inp.gamma[0] == pytest.approx(0.0, abs=1e-12)
    assert inp.rho[0] == pytest.approx(R0 - (h - 0.1), abs=1e-12)       # Rl = h - road
    assert inp.rho_dot[0] == pytest.approx(-vz, abs=1e-12)              # compressing
    assert (inp.twist_ns[0], inp.deflection_ns[0]) == (7, 7)
    twist_ns, vertical_ns, contact = w.liveness_inputs()
    assert (twist_ns[0], vertical_ns[0], contact[0]) == (7, 7, True)


def test_cambered_wheel_by_hand(tire):
    w = TireWheels(Recorder(1), hub_setup(tire))
    g, h = 0.08, 0.30
    assert w.take_odom(0, (0.0, 0.0, h), qzx(-0.4, g), (5.0, 0.0, 0.0), (0.0, 0.0, 0.0),
                       1) is None
    assert w.inputs.gamma[0] == pytest.approx(g, abs=1e-12)
    assert w.inputs.rho[0] == pytest.approx(R0 - h / math.cos(g), abs=1e-12)


def test_lifted_wheel_has_no_contact_and_no_load(tire):
    w = TireWheels(Recorder(1), hub_setup(tire))
    assert w.take_odom(0, (0.0, 0.0, R0 + 0.01), qz(0.0), (3.0, 0.0, -1.0), (0.0, 9.0, 0.0),
                       5) is None
    assert (w.inputs.rho[0], w.inputs.rho_dot[0]) == (0.0, 0.0)
    assert w.liveness_inputs()[2] == [False]
    w.set_loads([True])
    assert w.fz == [0.0]


@pytest.mark.parametrize(('orientation', 'linear', 'reason'), [
    ((0.0, 0.0, 0.0, 0.0), (1.0, 0.0, 0.0), BAD_POSE),              # unset quaternion
    ((0.0, 0.0, 0.0, 1.0), (math.nan, 0.0, 0.0), BAD_POSE),
    ((0.0, 0.0, 0.0, 1.0), (2.0 * MAX_SPEED, 0.0, 0.0), OUT_OF_RANGE),
])
def test_rejected_odometry_changes_nothing(tire, orientation, linear, reason):
    w = TireWheels(Recorder(1), hub_setup(tire))
    assert w.take_odom(0, (0.0, 0.0, 0.3), qz(0.0), (4.0, 0.0, 0.0), (0.0, 1.0, 0.0),
                       3) is None
    before = {k: list(v) for k, v in vars(w.inputs).items() if isinstance(v, list)}
    bad = w.take_odom(0, (0.0, 0.0, 0.3), orientation, linear, (0.0, 1.0, 0.0), 9)
    assert bad is not None
    assert bad.reason == reason
    assert {k: list(v) for k, v in vars(w.inputs).items() if isinstance(v, list)} == before


# ----------------------------------------------------------------- stage 2: loads

def test_load_from_deflection_with_damping_by_hand(tire):
    w = TireWheels(Recorder(1), hub_setup(tire))
    rho, vz = 0.02, -0.3
    w.take_odom(0, (0.0, 0.0, R0 - rho), qz(0.0), (10.0, 0.0, vz), (0.0, 30.0, 0.0), 1)
    w.set_loads([True])
    assert w.fz[0] == pytest.approx(K * rho + C * -vz, rel=1e-12)
    w.set_loads([False])                                  # a wheel not stepped: no load
    assert w.fz == [0.0]


def test_e116_terms_come_from_the_last_recorded_row(tire):
    """E116: Fz_el = K·ρ·(1 + Q_V2·(R0/LONGVL)·|Ω| - (Q_FCX·Fx/FN)² - (Q_FCY·Fy/FN)²)."""
    P = dataclasses.replace(tire, Q_V2=0.04, Q_FCX=0.3, Q_FCY=0.2)
    rows = [(2000.0, -1500.0, *([0.0] * 11))]
    w = TireWheels(Recorder(1, rows), hub_setup(P))
    rho, Om = 0.015, 40.0
    w.take_odom(0, (0.0, 0.0, R0 - rho), qz(1.1), (12.0, 0.0, 0.0), (0.0, Om, 0.0), 1)
    speed = 1.0 + 0.04 * (R0 / P.LONGVL) * Om
    w.set_loads([True])                                   # nothing recorded yet: Fx = Fy = 0
    assert w.fz[0] == pytest.approx(K * rho * speed, rel=1e-12)
    w.record(w.step_rows(1e-3))
    w.set_loads([True])
    e = speed - (0.3 * 2000.0 / FNOMIN) ** 2 - (0.2 * 1500.0 / FNOMIN) ** 2
    assert w.fz[0] == pytest.approx(K * rho * e, rel=1e-12)


def test_road_wheels_load_or_deflection(tire):
    setup = WheelSetup((tire, tire), ('road', 'road'), ('load', 'deflection'))
    w = TireWheels(Recorder(2), setup)
    assert w.inputs.set_load(0, 3210.0, 4) is None
    assert w.inputs.set_deflection(1, 0.01, 6) is None    # first message: ρ̇ = 0
    _twist_ns, vertical_ns, contact = w.liveness_inputs()
    assert vertical_ns == [4, 6]
    assert contact == [True, True]
    w.set_loads([True, True])
    assert w.fz == [3210.0, pytest.approx(K * 0.01, rel=1e-12)]


# ----------------------------------------------------------------- stage 3: the model step

def test_model_steps_the_held_inputs_and_loads(tire):
    model = Recorder(2)
    w = TireWheels(model, hub_setup(tire, n=2))
    w.take_odom(0, (0.0, 0.0, R0 - 0.01), qz(0.0), (8.0, 0.5, 0.0), (0.0, 25.0, 0.1), 1)
    w.take_odom(1, (3.0, 0.0, R0 - 0.02), qz(0.0), (9.0, -0.5, 0.0), (0.0, 26.0, -0.1), 1)
    w.set_loads([True, True])
    rows = w.step_rows(2e-3)
    assert rows == model.rows
    dt, (Vx, Vy, omega, yaw_rate, gamma, Fz) = model.seen[-1]
    assert dt == 2e-3
    assert Vx == pytest.approx([8.0, 9.0])
    assert Vy == pytest.approx([0.5, -0.5])
    assert omega == pytest.approx([25.0, 26.0])
    assert yaw_rate == pytest.approx([0.1, -0.1])
    assert gamma == pytest.approx([0.0, 0.0], abs=1e-12)
    assert Fz == pytest.approx([K * 0.01, K * 0.02], rel=1e-12)


def test_model_without_step_rows_is_converted(tire):
    class ArraysOnly:
        def step(self, dt, wheel):
            n = len(wheel.Vx)
            return TireForces(*(np.full(n, float(k)) for k in range(13)))

    w = TireWheels(ArraysOnly(), hub_setup(tire, n=2))
    assert w.step_rows(1e-3) == [tuple(float(k) for k in range(13))] * 2


# ----------------------------------------------------------------- stage 4: wrenches

def test_hub_wrench_rotated_and_moved_to_the_centre_by_hand(tire):
    Fx, Fy, Fz, Mx, My, Mz = 1200.0, -800.0, 4000.0, 15.0, -30.0, 45.0
    rows = [(Fx, Fy, Fz, Mx, My, Mz, *([0.0] * 7))]
    w = TireWheels(Recorder(1, rows), hub_setup(tire))
    psi, h, P = 0.6, 0.33, np.array([2.0, -1.0, 0.33])
    w.take_odom(0, tuple(P), qz(psi), (5.0, 0.0, 0.0), (0.0, 15.0, 0.0), 1)
    got = w.wrench(0, w.step_rows(1e-3)[0])
    c, s = math.cos(psi), math.sin(psi)
    xW, yW, n = np.array([c, s, 0.0]), np.array([-s, c, 0.0]), np.array([0.0, 0.0, 1.0])
    F = Fx * xW + Fy * yW + Fz * n
    M = Mx * xW + My * yW + Mz * n + np.cross(np.array([0.0, 0.0, -h]), F)   # C - P
    assert got == pytest.approx((*F, *M), abs=1e-9)


def test_road_wheel_wrench_at_contact_or_centre_by_hand(tire):
    Rl = 0.31
    row = (100.0, 200.0, 3000.0, 4.0, 5.0, 6.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.3, Rl)
    for point, expected in (('contact', (100.0, 200.0, 3000.0, 4.0, 5.0, 6.0)),
                            ('wheel_center', (100.0, 200.0, 3000.0, 4.0 + Rl * 200.0,
                                              5.0 - Rl * 100.0, 6.0))):
        w = TireWheels(Recorder(1), WheelSetup((tire,), ('road',), ('load',),
                                               output_point=point))
        assert w.wrench(0, row) == pytest.approx(expected, abs=1e-12)
    assert to_wheel_center(100.0, 200.0, 4.0, 5.0, Rl) == pytest.approx(
        (4.0 + Rl * 200.0, 5.0 - Rl * 100.0))


def test_wrenches_record_and_give_each_wheel_its_wrench(tire):
    """wrenches(): the rows recorded (E116 terms, last_rows), zeros for a wheel not stepped,
    None for a non-finite row, the row itself at C, moved for wheel_center, hub by wrench()."""
    Rl = 0.31
    row = (100.0, 200.0, 3000.0, 4.0, 5.0, 6.0, 0.1, 0.2, 0.0, 0.0, 0.0, 0.3, Rl)
    bad = [(*row[:3], math.nan, *row[4:]), (*row[:12], math.inf)]
    setup = WheelSetup((tire,) * 5, ('road',) * 5, ('load',) * 5)
    w = TireWheels(Recorder(5), setup)
    rows = [row, (-1.0, -2.0, *row[2:]), *bad, row]
    got = w.wrenches(rows, [True, False, True, True, True])
    assert got == [row[:6], (0.0,) * 6, None, None, row[:6]]
    assert w.last_rows is rows
    assert w._fx == [100.0, -1.0, 100.0, 100.0, 100.0]     # every row, stepped or not
    assert w._fy == [200.0, -2.0, 200.0, 200.0, 200.0]
    w.configure(setup._replace(output_point='wheel_center'))
    assert w.wrenches([row] * 5, [True] * 5)[0] == pytest.approx(
        (100.0, 200.0, 3000.0, 4.0 + Rl * 200.0, 5.0 - Rl * 100.0, 6.0), abs=1e-12)
    h = TireWheels(Recorder(1, [row]), hub_setup(tire))
    h.take_odom(0, (2.0, -1.0, 0.33), qz(0.6), (5.0, 0.0, 0.0), (0.0, 15.0, 0.0), 1)
    assert h.wrenches([row], [True]) == [h.wrench(0, row)]


def test_loads_follow_forces_only_with_deflection_or_hub_wheels(tire):
    road = WheelSetup((tire, tire), ('road', 'road'), ('load', 'load'))
    w = TireWheels(Recorder(2), road)
    assert not w.loads_follow_forces
    w.configure(road._replace(vertical=('load', 'deflection')))
    assert w.loads_follow_forces
    assert TireWheels(Recorder(1), hub_setup(tire)).loads_follow_forces


# ----------------------------------------------------------------- all stages, real model

def test_step_hub_equals_road_input_fed_by_hand(tire):
    """A hub wheel and a road wheel fed with its hand-computed slips, camber and deflection:
    the same model row; the hub wrench is the road one rotated by the heading, moved to P."""
    psi, g, h, V, Om, r = -0.9, 0.05, 0.31, 14.0, 44.0, 0.2
    setup = WheelSetup((tire, tire), ('hub', 'road'), ('deflection', 'deflection'))
    w = TireWheels(build_model('steady_state', (tire, tire), (False, False)), setup)
    rho = R0 - h / math.cos(g)
    inp = w.inputs
    assert inp.set_twist(1, V, 0.0, Om, r, 1) is None          # road wheel, by hand
    assert inp.set_camber(1, g) is None
    assert inp.set_deflection(1, rho, 1) is None              # first message: ρ̇ = 0
    # hub wheel: ω = Ω·a + r·n (no camber rate), in body axes a = (0, 1, 0) and
    # n = Rx(g)ᵀ·z = (0, sin g, cos g); its centre moves along x_W = body x at V
    ang = (0.0, Om + r * math.sin(g), r * math.cos(g))
    lin = (V, 0.0, 0.0)
    assert w.take_odom(0, (0.0, 0.0, h), qzx(psi, g), lin, ang, 1) is None
    assert inp.omega[0] == pytest.approx(Om, abs=1e-9)
    assert inp.yaw_rate[0] == pytest.approx(r, abs=1e-9)
    assert inp.rho[0] == pytest.approx(rho, abs=1e-12)
    w.set_loads([True, True])
    assert w.fz[0] == pytest.approx(w.fz[1], rel=1e-12)
    assert w.fz[0] == pytest.approx(K * rho, rel=1e-12)
    rows = w.step_rows(1e-3)
    assert rows[0] == pytest.approx(rows[1], rel=1e-9, abs=1e-9)
    Fx, Fy, Fz, Mx, My, Mz = rows[1][:6]
    Rl = h / math.cos(g)
    c, s, cg, sg = math.cos(psi), math.sin(psi), math.cos(g), math.sin(g)
    xW, yW, n = np.array([c, s, 0.0]), np.array([-s, c, 0.0]), np.array([0.0, 0.0, 1.0])
    F = Fx * xW + Fy * yW + Fz * n
    u = -cg * n + sg * yW                                    # P -> C, in the wheel plane
    M = Mx * xW + My * yW + Mz * n + np.cross(Rl * u, F)
    assert w.wrench(0, rows[0]) == pytest.approx((*F, *M), rel=1e-9, abs=1e-6)


def test_step_runs_the_stages_in_order_and_names_a_rejected_wheel(tire):
    P = dataclasses.replace(tire, Q_FCX=0.5)
    rows = [(1000.0, 0.0, *([0.0] * 11))] * 2
    model = Recorder(2, rows)
    w = TireWheels(model, hub_setup(P, n=2))
    rho = 0.01
    odoms = [Odom((0.0, 0.0, R0 - rho), qz(0.0), (5.0, 0.0, 0.0)),
             Odom((2.0, 0.0, R0 - rho), qz(0.0), (5.0, 0.0, 0.0))]
    first = w.step(1e-3, odoms)
    assert model.seen[-1][1][5] == pytest.approx([K * rho] * 2, rel=1e-12)   # Fx = 0 before
    assert first[0][:3] == pytest.approx((1000.0, 0.0, 0.0))                  # rotated by 0
    w.step(1e-3, odoms)                   # E116 with the Fx of the first step
    e = 1.0 - (0.5 * 1000.0 / FNOMIN) ** 2
    assert model.seen[-1][1][5] == pytest.approx([K * rho * e] * 2, rel=1e-12)
    odoms[1] = Odom((2.0, 0.0, R0 - rho), (0.0, 0.0, 0.0, 0.0))
    with pytest.raises(ModelInputError, match='wheel 1'):
        w.step(1e-3, odoms)


def test_for_hub_mirrors_the_other_side_and_set_params_updates_the_load(tire):
    assert tire.TYRESIDE == 'LEFT'
    w = TireWheels.for_hub((tire, tire), ('left', 'right'), 'steady_state')
    assert isinstance(w.model, MirroredModel)
    assert w.model.mirror == (False, True)
    assert not isinstance(TireWheels.for_hub((tire,), ('',), 'steady_state').model,
                          MirroredModel)
    rho = 0.02
    for i in range(2):
        w.take_odom(i, (0.0, 2.0 * i, R0 - rho), qz(0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 1)
    w.set_params(1, dataclasses.replace(tire, VERTICAL_STIFFNESS=2.0 * K))
    w.set_loads([True, True])
    assert w.fz == [pytest.approx(K * rho, rel=1e-12), pytest.approx(2.0 * K * rho, rel=1e-12)]


def test_lifted_wheel_real_model_gives_a_zero_wrench(tire):
    w = TireWheels.for_hub((tire,), ('',), 'contact_mass')
    [v] = w.step(1e-3, [Odom((0.0, 0.0, R0 + 0.05), qz(0.3), (10.0, 0.0, 0.0),
                             (0.0, 30.0, 0.0))])
    assert v == pytest.approx((0.0,) * 6, abs=1e-12)


def test_configure_switches_a_road_wheel_between_load_and_deflection(tire):
    w = TireWheels(Recorder(1), WheelSetup((tire,), ('road',), ('load',)))
    w.inputs.set_load(0, 1234.0, 1)
    w.inputs.set_deflection(0, 0.01, 2)
    w.set_loads([True])
    assert w.fz == [1234.0]
    w.configure(WheelSetup((tire,), ('road',), ('deflection',)))
    w.set_loads([True])
    assert w.fz == [pytest.approx(K * 0.01, rel=1e-12)]
    assert w.liveness_inputs()[1] == [2]
    with pytest.raises(ValueError, match='2 wheels'):
        w.configure(WheelSetup((tire, tire), ('road',) * 2, ('load',) * 2))
