"""ros_io / ros_params without DDS: conventions, input checks, validation, coercion."""

import math
import types

import pytest

pytest.importorskip('rclpy')

from geometry_msgs.msg import TwistStamped
from rclpy.parameter import Parameter

from pac2002_ros import ros_io, ros_params
from pac2002_ros.errors import ParamError
from pac2002_ros.model.modes import PRESETS
from pac2002_ros.model.params import SCALING_NAMES, read_tir
from pac2002_ros.model.transient import MODELS
from pac2002_ros.resources import default_tir_path

# The issue's list: every one of these must be a live parameter.
ISSUE_SCALING = ('LFZO LCX LMUX LEX LKX LHX LVX LGAX LCY LMUY LEY LKY LHY LVY LGAY LTR LRES '
                 'LGAZ LXAL LYKA LVYKA LS LSGKP LSGAL LGYR LMX LVMX LMY').split()


def twist(vx=0.0, vy=0.0, om=0.0, yr=0.0):
    return vx, vy, om, yr


def test_public_names():
    assert ros_io.INPUT_TOPICS == ('twist', 'load', 'camber', 'deflection')
    assert ros_io.OUTPUT_TOPICS == ('wrench', 'slip')
    assert ros_io.SLIP_LABELS == ('kappa', 'alpha', 'phit', 'kappa_t', 'alpha_t', 'Re', 'Rl')
    assert ros_io.wheel_topic('fl', 'wrench') == 'fl/wrench'
    assert set(ISSUE_SCALING) <= set(SCALING_NAMES)
    names = {s.name for s in ros_params.GLOBAL_SPECS}
    assert {'tir_file', 'transient_model', 'turn_slip', 'rate_hz', 'input_timeout',
            'preset', 'output_point'} <= names
    assert ros_params.TRANSIENT_MODELS == tuple(MODELS)
    assert ros_params.PRESETS is PRESETS
    assert ros_params.OUTPUT_POINTS is ros_io.OUTPUT_POINTS


def test_qos_matches_both_publisher_kinds():
    from rclpy.qos import ReliabilityPolicy
    # a best-effort reader matches reliable and best-effort writers; a reliable writer matches
    # reliable and best-effort readers
    assert ros_io.INPUT_QOS.reliability == ReliabilityPolicy.BEST_EFFORT
    assert ros_io.OUTPUT_QOS.reliability == ReliabilityPolicy.RELIABLE
    assert 1 <= ros_io.OUTPUT_QOS.depth <= 10


def test_inputs_accept_and_reject():
    inp = ros_io.WheelInputs(2)
    assert inp.set_twist(1, *twist(10.0, -0.5, 33.0, 0.2), 5) is None
    assert (inp.Vx[1], inp.Vy[1], inp.omega[1], inp.yaw_rate[1], inp.twist_ns[1]) == (
        10.0, -0.5, 33.0, 0.2, 5)
    assert inp.Vx[0] == 0.0
    assert inp.twist_ns[0] == 0
    # NaN/Inf or implausible: rejected, nothing changes
    for bad in (twist(math.nan), twist(0, math.inf), twist(0, 0, -math.inf), twist(2e3)):
        assert inp.set_twist(1, *bad, 9) is not None
    assert inp.Vx[1] == 10.0
    assert inp.twist_ns[1] == 5
    assert inp.set_load(0, 3000.0, 7) is None
    assert inp.Fz[0] == 3000.0
    assert inp.set_load(0, -50.0, 8) is None
    assert inp.Fz[0] == 0.0
    assert inp.set_load(0, math.nan, 9) == ros_io.NOT_FINITE
    assert inp.load_ns[0] == 8
    assert inp.set_load(0, 1e9, 9) == ros_io.OUT_OF_RANGE
    assert inp.set_camber(0, 0.05) is None
    assert inp.gamma[0] == 0.05
    assert inp.set_camber(0, 2.0) == ros_io.OUT_OF_RANGE
    assert inp.gamma[0] == 0.05
    assert inp.set_deflection(0, 0.01, 1_000_000) is None
    assert inp.set_deflection(0, 0.012, 2_000_000) is None
    assert inp.rho_dot[0] == pytest.approx(2.0)   # 2 mm in 1 ms


def test_wheel_center_transfer_is_r_cross_f():
    # r = C - centre = (0, 0, -Rl): M_centre = M_C + r x F
    Fx, Fy, Fz, Mx, My, Rl = -1200.0, 800.0, 4000.0, 15.0, -30.0, 0.3
    r, F = (0.0, 0.0, -Rl), (Fx, Fy, Fz)
    cross = (r[1] * F[2] - r[2] * F[1], r[2] * F[0] - r[0] * F[2])
    assert ros_io.to_wheel_center(Fx, Fy, Mx, My, Rl) == pytest.approx(
        (Mx + cross[0], My + cross[1]))


def test_slip_layout_is_labelled():
    from std_msgs.msg import Float64MultiArray
    m = Float64MultiArray()
    ros_io.slip_layout(m)
    assert m.layout.dim[0].label.split(',') == list(ros_io.SLIP_LABELS)
    assert m.layout.dim[0].size == len(ros_io.SLIP_LABELS)


class FakeNode:
    """declare_parameter only, with overrides, as rclpy's Node does."""

    def __init__(self, **overrides):
        self.overrides = {k.replace('__', '.'): v for k, v in overrides.items()}
        self.declared = {}

    def declare_parameter(self, name, value, descriptor):
        self.declared[name] = descriptor
        return types.SimpleNamespace(value=self.overrides.get(name, value))


def config(**overrides):
    return ros_params.declare(FakeNode(**overrides))


def test_declare_defaults_and_descriptors():
    node = FakeNode(wheels=['fl', 'fr'])
    cfg = ros_params.declare(node)
    tire = read_tir(default_tir_path())
    assert cfg.wheels == ('fl', 'fr')
    assert cfg.transient_model == 'contact_mass'
    assert cfg.rate_hz == 1000.0
    assert cfg.frame_id == ('', '')
    assert ros_params.frame_ids(cfg) == ('fl_contact', 'fr_contact')
    center = config(wheels=['fl', 'fr'], output_point='wheel_center', fr__frame_id='x')
    assert ros_params.frame_ids(center) == ('fl_wheel', 'x')
    assert cfg.mu == (1.0, 1.0)
    assert cfg.scaling['LMUY'] == tire.LMUY
    for name, d in node.declared.items():
        assert d.description, name
    assert node.declared['rate_hz'].read_only
    assert node.declared['wheels'].read_only
    for n in ('rate_hz', 'input_timeout', 'scaling.LMUY', 'fl.mu'):
        d = node.declared[n]
        assert d.dynamic_typing, n
        assert d.floating_point_range, n
    assert node.declared['slip_decimation'].integer_range


def test_integer_override_for_double():
    cfg = config(rate_hz=500, scaling__LMUY=1, wheel__mu=2)
    assert cfg.rate_hz == 500.0
    assert isinstance(cfg.rate_hz, float)
    assert cfg.scaling['LMUY'] == 1.0
    assert cfg.mu == (2.0,)


@pytest.mark.parametrize(('name', 'value'), [
    ('rate_hz', 0.0), ('rate_hz', math.nan), ('input_timeout', -1.0), ('scaling__LMUY', -0.1),
    ('wheel__mu', math.inf), ('transient_model', 'magic'), ('preset', 'adams'),
    ('output_point', 'hub'), ('wheels', []), ('wheels', ['fl', 'fl']), ('wheels', ['1x']),
    ('tir_file', '/nonexistent/x.tir'), ('turn_slip', 1), ('slip_decimation', 2.5),
])
def test_declare_rejects(name, value):
    with pytest.raises(ParamError) as err:
        config(**{name: value})
    assert name.replace('__', '.').split('.')[-1] in str(err.value)


def test_apply_builds_candidate_without_touching_current():
    cfg = config(wheels=['fl', 'fr'])
    new = ros_params.apply(cfg, [Parameter('scaling.LMUY', value=0.5),
                                 Parameter('fr.mu', value=0.8)])
    assert cfg.scaling['LMUY'] == 1.0
    assert cfg.mu == (1.0, 1.0)
    assert new.scaling['LMUY'] == 0.5
    assert new.mu == (1.0, 0.8)
    fl, fr = new.wheel_params
    assert fl.LMUY == 0.5
    assert fl.LMUX == cfg.scaling['LMUX']
    assert fr.LMUY == pytest.approx(0.4)
    assert fr.LMUX == pytest.approx(0.8 * cfg.scaling['LMUX'])
    assert not ros_params.needs_new_model(cfg, new)
    # only mu of one wheel: the other wheel keeps its parameter object
    only = ros_params.apply(cfg, [Parameter('fr.mu', value=0.5)])
    assert only.wheel_params[0] is cfg.wheel_params[0]
    assert ros_params.apply(cfg, [Parameter('use_sim_time', value=True)]) is cfg
    swap = ros_params.apply(cfg, [Parameter('transient_model', value='steady_state')])
    assert ros_params.needs_new_model(cfg, swap)


def test_mu_toggle_reuses_the_derived_tires():
    """A μ-split toggling W.mu (one parameter at a time) shares the derived TireParams: the
    same values as a fresh dataclasses.replace, the same object for the same request, and
    never another tire's (a tire equal in value but another object gets its own)."""
    import dataclasses

    cfg = config(wheels=['fl', 'fr'])
    P = cfg.tire
    wet = ros_params.apply(cfg, [Parameter('fr.mu', value=0.6)])
    dry = ros_params.apply(wet, [Parameter('fr.mu', value=1.0)])
    again = ros_params.apply(dry, [Parameter('fr.mu', value=0.6)])
    want = dataclasses.replace(P, LMUX=P.LMUX * 0.6, LMUY=P.LMUY * 0.6)
    assert wet.wheel_params[1] == want
    assert again.wheel_params[1] is wet.wheel_params[1]
    assert dry.wheel_params[1] == P
    twin = dataclasses.replace(P)                       # equal values, another object
    mine = ros_params._wheel_params(twin, {}, (0.6,))[0]
    assert mine == want
    assert mine is not wet.wheel_params[1]
    scaled = ros_params._wheel_params(P, {'LMUY': 0.5}, (1.0, 0.6))
    assert scaled[0] == dataclasses.replace(P, LMUY=0.5)
    assert scaled[1] == dataclasses.replace(P, LMUY=0.5 * 0.6, LMUX=P.LMUX * 0.6)


@pytest.mark.parametrize('param', [
    Parameter('scaling.LMUY', value=-1.0), Parameter('scaling.LMUY', value='big'),
    Parameter('scaling.LMUY', value=math.nan), Parameter('scaling.LMUY'),
    Parameter('fl.mu', value=11.0), Parameter('rate_hz', value=100.0),
    Parameter('wheels', value=['a']), Parameter('tir_file', value='/no/such.tir'),
    Parameter('transient_model', value=3),
], ids=lambda p: f'{p.name}={p.value!r}')
def test_apply_rejects_naming_the_parameter(param):
    cfg = config(wheels=['fl'])
    with pytest.raises(ParamError) as err:
        ros_params.apply(cfg, [Parameter('scaling.LMUX', value=0.9), param])
    assert param.name in str(err.value)


def test_coerce_integer_literals():
    cfg = config(wheels=['fl'])
    out = ros_params.coerce(cfg, [
        Parameter('scaling.LMUY', value=1), Parameter('fl.mu', value=2),
        Parameter('slip_decimation', value=5.0), Parameter('tir_file', value='x'),
        Parameter('use_sim_time', value=True)])
    assert [p.type_ for p in out] == [Parameter.Type.DOUBLE, Parameter.Type.DOUBLE,
                                      Parameter.Type.INTEGER, Parameter.Type.STRING,
                                      Parameter.Type.BOOL]
    assert out[0].value == 1.0
    assert out[2].value == 5


def test_tir_file_resolution(tmp_path):
    assert ros_params.resolve_tir('') == default_tir_path()
    assert ros_params.resolve_tir(default_tir_path().name) == default_tir_path()
    bad = tmp_path / 'bad.tir'
    bad.write_text('[MODEL]\nFITTYP = 6\n')
    with pytest.raises(ParamError) as err:
        config(tir_file=str(bad))
    assert 'tir_file' in str(err.value)
    assert 'bad.tir' in str(err.value)


@pytest.mark.parametrize('frame_id', ['', 'a', 'ab', 'abc', 'abcd', 'fl_contact_x', 'x' * 37])
def test_parse_serialized_inputs(frame_id):
    from rclpy.serialization import serialize_message
    from std_msgs.msg import Float64

    m = TwistStamped()
    m.header.frame_id = frame_id
    m.header.stamp.sec, m.header.stamp.nanosec = 12, 34
    m.twist.linear.x, m.twist.linear.y, m.twist.linear.z = 19.5, -0.25, 7.0
    m.twist.angular.x, m.twist.angular.y, m.twist.angular.z = 3.0, 61.25, -0.125
    assert ros_io.parse_twist(serialize_message(m)) == (19.5, -0.25, 61.25, -0.125)
    for v in (4321.5, -0.0, math.nan, math.inf):
        got = ros_io.parse_float64(serialize_message(Float64(data=v)))
        assert got == v or (math.isnan(v) and math.isnan(got))


@pytest.mark.parametrize(('kind', 'endian', 'align'), [
    (b'\x00\x00', '>', 8), (b'\x00\x01', '<', 8), (b'\x00\x06', '>', 4),
    (b'\x00\x07', '<', 4)])
def test_parse_other_encapsulations(kind, endian, align):
    import struct
    # CDR by hand (XTypes 7.6.3.1.2): header, stamp, frame_id, padding, 6 doubles
    fid = b'fl\x00'
    body = struct.pack(endian + 'iII', 1, 2, len(fid)) + fid
    body += b'\x00' * (-len(body) % align)
    body += struct.pack(endian + '6d', 1.0, 2.0, 3.0, 4.0, 5.0, 6.0)
    assert ros_io.parse_twist(kind + b'\x00\x00' + body) == (1.0, 2.0, 5.0, 6.0)
    assert ros_io.parse_float64(kind + b'\x00\x00' + struct.pack(endian + 'd', 2.5)) == 2.5


@pytest.mark.parametrize('frame_id', ['', 'fl_contact', 'abcdefg', 'rad_ü'])
def test_serialized_wrench_reads_back(frame_id):
    from geometry_msgs.msg import WrenchStamped
    from rclpy.serialization import deserialize_message

    out = ros_io.WheelOutputs(['x', frame_id])
    assert out.raw
    data = out.fill_wrench(1, 1_797_000_000, 999_999_999, -1.0, 2.5, 4000.0, 0.1, -7.0, 33.0)
    m = deserialize_message(data, WrenchStamped)
    assert m.header.frame_id == frame_id
    assert (m.header.stamp.sec, m.header.stamp.nanosec) == (1_797_000_000, 999_999_999)
    f, t = m.wrench.force, m.wrench.torque
    assert (f.x, f.y, f.z, t.x, t.y, t.z) == (-1.0, 2.5, 4000.0, 0.1, -7.0, 33.0)


def test_serialized_slip_reads_back():
    """W/slip as bytes: the layout of slip_layout and the values, as rclpy reads them."""
    from rclpy.serialization import deserialize_message
    from std_msgs.msg import Float64MultiArray

    out = ros_io.WheelOutputs(['fl_contact', 'fr_contact'])
    assert out.raw_slip
    values = (0.05, -0.02, 0.3, 0.04, -0.01, 0.33, 0.31)
    m = deserialize_message(out.fill_slip(1, values), Float64MultiArray)
    assert tuple(m.data) == values
    (dim,) = m.layout.dim
    assert (dim.label, dim.size, dim.stride) == (','.join(ros_io.SLIP_LABELS), 7, 7)
    assert m.layout.data_offset == 0


def test_wrench_writers_equal_fill_wrench():
    out = ros_io.WheelOutputs(['fl_contact', 'x'])
    args = (12, 345, 1.0, -2.0, 3.0, -4.0, 5.0, -6.0)
    for i in range(2):
        assert out.write[i](*args) == out.fill_wrench(i, *args)
    out.set_frames(['a', 'bb'])
    assert out.write[1](*args) == out.fill_wrench(1, *args)
    assert b'bb' in out.write[1](*args)


def test_wrench_writers_fall_back_to_message_objects():
    from geometry_msgs.msg import WrenchStamped

    out = ros_io.WheelOutputs(['fl_contact'])
    out._raw_ok = lambda i, frame_id: False         # the middleware would not read our bytes
    out.set_frames(['fl_wheel'])
    assert not out.raw
    m = out.write[0](12, 345, 1.0, -2.0, 3.0, -4.0, 5.0, -6.0)
    assert isinstance(m, WrenchStamped)
    assert m.header.frame_id == 'fl_wheel'
    assert (m.header.stamp.sec, m.wrench.force.y, m.wrench.torque.z) == (12, -2.0, -6.0)
