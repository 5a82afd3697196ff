"""ros_wire: the raw CDR readers against rclpy's serializer, and fuzzed with hypothesis.

An independent CDR writer (``Cdr`` below, written from XTypes 7.6.3.1.2, not from ros_wire)
produces every encapsulation kind and byte order; its CDR_LE output is first checked against
rclpy (same length as ``serialize_message`` of the same message, and ``deserialize_message``
reads it back as that message; rclpy's padding bytes are not zeroed, so no byte equality),
so the other kinds are trusted too.
"""

import math
import struct
import subprocess
import sys

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
import pytest

from pac2002_ros import ros_io, ros_wire

rclpy = pytest.importorskip('rclpy')

from geometry_msgs.msg import TwistStamped  # noqa: E402
from rclpy.serialization import deserialize_message, serialize_message  # noqa: E402
from std_msgs.msg import Float64  # noqa: E402

nav_msgs = pytest.importorskip('nav_msgs.msg')

# (kind bytes, byte order, max alignment)
KINDS = [(b'\x00\x00', '>', 8), (b'\x00\x01', '<', 8), (b'\x00\x06', '>', 4),
         (b'\x00\x07', '<', 4)]
KIND_IDS = ['CDR_BE', 'CDR_LE', 'CDR2_BE', 'CDR2_LE']
OTHER = [b'\x00\x02', b'\x00\x03', b'\x00\x08', b'\x00\x09', b'\x00\x0a', b'\x00\x0b']
PARSERS = [ros_wire.parse_twist, ros_wire.parse_float64, ros_wire.parse_odometry,
           ros_wire.parse_wrench,
           ros_io.parse_twist, ros_io.parse_float64]


class Cdr:
    """Minimal CDR writer: primitives aligned to min(size, max_align) from the body start."""

    def __init__(self, kind: bytes, endian: str, max_align: int) -> None:
        self.head = kind + b'\x00\x00'
        self.e, self.a = endian, max_align
        self.body = bytearray()

    def _put(self, fmt: str, *v) -> None:
        size = struct.calcsize(fmt)
        a = min(size, self.a)
        self.body += b'\x00' * (-len(self.body) % a)
        self.body += struct.pack(self.e + fmt, *v)

    def i32(self, v):
        self._put('i', v)

    def u32(self, v):
        self._put('I', v)

    def f64(self, v):
        self._put('d', v)

    def string(self, s: str) -> None:
        b = s.encode('utf-8') + b'\x00'
        self.u32(len(b))
        self.body += b

    def bytes(self) -> bytes:
        return self.head + bytes(self.body)


def cdr_twist(kind, e, a, frame_id, vals, stamp=(12, 34)):
    w = Cdr(kind, e, a)
    w.i32(stamp[0])
    w.u32(stamp[1])
    w.string(frame_id)
    for v in vals:
        w.f64(v)
    return w.bytes()


def cdr_float64(kind, e, a, v):
    w = Cdr(kind, e, a)
    w.f64(v)
    return w.bytes()


def cdr_odometry(kind, e, a, stamp, frame_id, child, pose, pose_cov, twist, twist_cov):
    w = Cdr(kind, e, a)
    w.i32(stamp[0])
    w.u32(stamp[1])
    w.string(frame_id)
    w.string(child)
    for v in (*pose, *pose_cov, *twist, *twist_cov):
        w.f64(v)
    return w.bytes()


def odometry_msg(stamp, frame_id, child, pose, pose_cov, twist, twist_cov):
    m = nav_msgs.Odometry()
    m.header.stamp.sec, m.header.stamp.nanosec = stamp
    m.header.frame_id, m.child_frame_id = frame_id, child
    p, q = m.pose.pose.position, m.pose.pose.orientation
    p.x, p.y, p.z, q.x, q.y, q.z, q.w = pose
    m.pose.covariance = list(pose_cov)
    lin, ang = m.twist.twist.linear, m.twist.twist.angular
    lin.x, lin.y, lin.z, ang.x, ang.y, ang.z = twist
    m.twist.covariance = list(twist_cov)
    return m


def assert_writer_ok(msg, ours: bytes) -> None:
    """Our CDR_LE bytes: rclpy's length, and rclpy reads them back as `msg`."""
    assert len(ours) == len(serialize_message(msg))
    back = deserialize_message(ours, type(msg))
    assert serialize_message(back) == serialize_message(msg) or repr(back) == repr(msg)


def same(a, b) -> bool:
    """Equal, NaN equal to NaN."""
    if isinstance(a, float) and isinstance(b, float):
        return a == b or (math.isnan(a) and math.isnan(b))
    if isinstance(a, tuple) and isinstance(b, tuple):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b, strict=True))
    return a == b


frames = st.text(st.characters(exclude_characters='\x00', exclude_categories=('Cs',)),
                 max_size=40)   # a CDR string cannot hold a NUL
doubles = st.floats(allow_nan=True, allow_infinity=True)
stamps = st.tuples(st.integers(-2**31, 2**31 - 1), st.integers(0, 2**32 - 1))
fuzz = settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])


# ----------------------------------------------------------------- against rclpy

@pytest.mark.parametrize('frame_id', ['', 'a', 'abc', 'abcd', 'fl_contact_x', 'ü' * 9, 'x' * 37])
def test_writer_matches_rclpy_twist(frame_id):
    m = TwistStamped()
    m.header.frame_id = frame_id
    m.header.stamp.sec, m.header.stamp.nanosec = 12, 34
    vals = (19.5, -0.25, 7.0, 3.0, 61.25, -0.125)
    (m.twist.linear.x, m.twist.linear.y, m.twist.linear.z,
     m.twist.angular.x, m.twist.angular.y, m.twist.angular.z) = vals
    data = serialize_message(m)
    assert_writer_ok(m, cdr_twist(b'\x00\x01', '<', 8, frame_id, vals))
    assert ros_wire.parse_twist(data) == (19.5, -0.25, 61.25, -0.125)


@given(stamp=stamps, frame_id=frames, child=frames,
       pose=st.lists(doubles, min_size=7, max_size=7),
       twist=st.lists(doubles, min_size=6, max_size=6),
       cov=st.lists(doubles, min_size=2, max_size=2))
@fuzz
def test_parse_odometry_matches_rclpy(stamp, frame_id, child, pose, twist, cov):
    pose_cov = [cov[0]] * 36
    twist_cov = [cov[1]] * 36
    m = odometry_msg(stamp, frame_id, child, pose, pose_cov, twist, twist_cov)
    data = serialize_message(m)
    assert_writer_ok(m, cdr_odometry(b'\x00\x01', '<', 8, stamp, frame_id, child, pose,
                                     pose_cov, twist, twist_cov))
    got = ros_wire.parse_odometry(data)
    assert got is not None
    assert (got.sec, got.nanosec, got.frame_id, got.child_frame_id) == (*stamp, frame_id, child)
    assert same(tuple(got[4:]), (*pose, *twist))


def test_parse_odometry_fields():
    m = odometry_msg((5, 6), 'odom', 'base_link', (1.0, 2.0, 3.0, 0.1, 0.2, 0.3, 0.9),
                     [7.0] * 36, (4.0, 5.0, 6.0, -1.0, -2.0, -3.0), [8.0] * 36)
    got = ros_wire.parse_odometry(serialize_message(m))
    assert got == ros_wire.Odometry(5, 6, 'odom', 'base_link', 1.0, 2.0, 3.0, 0.1, 0.2, 0.3,
                                    0.9, 4.0, 5.0, 6.0, -1.0, -2.0, -3.0)


@pytest.mark.parametrize('v', [4321.5, -0.0, math.nan, math.inf, -1e300])
def test_parse_float64_rclpy(v):
    data = serialize_message(Float64(data=v))
    assert_writer_ok(Float64(data=v), cdr_float64(b'\x00\x01', '<', 8, v))
    assert same(ros_wire.parse_float64(data), v)


# ----------------------------------------------------------------- every kind and byte order

@pytest.mark.parametrize(('kind', 'e', 'a'), KINDS, ids=KIND_IDS)
@given(frame_id=frames, vals=st.lists(doubles, min_size=6, max_size=6), v=doubles)
@fuzz
def test_every_kind_twist_float64(kind, e, a, frame_id, vals, v):
    got = ros_wire.parse_twist(cdr_twist(kind, e, a, frame_id, vals))
    assert same(got, (vals[0], vals[1], vals[4], vals[5]))
    assert same(ros_wire.parse_float64(cdr_float64(kind, e, a, v)), v)


@pytest.mark.parametrize(('kind', 'e', 'a'), KINDS, ids=KIND_IDS)
@given(stamp=stamps, frame_id=frames, child=frames,
       vals=st.lists(doubles, min_size=13, max_size=13))
@fuzz
def test_every_kind_odometry(kind, e, a, stamp, frame_id, child, vals):
    data = cdr_odometry(kind, e, a, stamp, frame_id, child, vals[:7], [0.5] * 36, vals[7:],
                        [0.25] * 36)
    got = ros_wire.parse_odometry(data)
    assert got is not None
    assert (got.sec, got.nanosec, got.frame_id, got.child_frame_id) == (*stamp, frame_id, child)
    assert same(tuple(got[4:]), tuple(vals))


@pytest.mark.parametrize(('kind', 'e', 'a'), KINDS, ids=KIND_IDS)
@given(frame_id=frames, child=frames, data=st.data())
@fuzz
def test_truncations_rejected(kind, e, a, frame_id, child, data):
    msgs = [
        (ros_wire.parse_twist, cdr_twist(kind, e, a, frame_id, [1.0] * 6)),
        (ros_wire.parse_float64, cdr_float64(kind, e, a, 1.0)),
        (ros_wire.parse_odometry, cdr_odometry(kind, e, a, (1, 2), frame_id, child, [1.0] * 7,
                                               [0.0] * 36, [1.0] * 6, [0.0] * 36)),
    ]
    for parse, full in msgs:
        cut = data.draw(st.integers(0, len(full) - 1))
        assert parse(full[:cut]) is None
        assert parse(full) is not None


def test_every_truncation_rejected():
    for kind, e, a in KINDS:
        for parse, full in [
                (ros_wire.parse_twist, cdr_twist(kind, e, a, 'fl', [1.0] * 6)),
                (ros_wire.parse_float64, cdr_float64(kind, e, a, 1.0)),
                (ros_wire.parse_odometry, cdr_odometry(kind, e, a, (1, 2), 'odom', 'base',
                                                       [1.0] * 7, [0.0] * 36, [1.0] * 6,
                                                       [0.0] * 36))]:
            for cut in range(len(full)):
                assert parse(full[:cut]) is None, (parse.__name__, kind, cut)


@pytest.mark.parametrize(('kind', 'e', 'a'), KINDS, ids=KIND_IDS)
def test_bad_strings_rejected(kind, e, a):
    good = cdr_twist(kind, e, a, 'abc', [1.0] * 6)
    n_at = 4 + 8
    for n in (0, 2**32 - 1, 2**31, len(good)):        # zero, huge, beyond the end
        bad = good[:n_at] + struct.pack(e + 'I', n) + good[n_at + 4:]
        assert ros_wire.parse_twist(bad) is None, n
    no_nul = good[:n_at + 4 + 3] + b'X' + good[n_at + 4 + 4:]
    assert ros_wire.parse_twist(no_nul) is None
    odo = cdr_odometry(kind, e, a, (1, 2), 'ab\xff', 'c', [1.0] * 7, [0.0] * 36, [1.0] * 6,
                       [0.0] * 36)
    assert ros_wire.parse_odometry(odo) is not None
    bad_utf8 = odo.replace('ab\xff'.encode(), b'ab\xff\xfe')   # same length, not UTF-8
    assert ros_wire.parse_odometry(bad_utf8) is None


# ----------------------------------------------------------------- hostile bytes

@given(st.binary(max_size=800))
@settings(max_examples=2000, deadline=None)
def test_random_bytes_never_raise(data):
    for parse in PARSERS:
        got = parse(data)
        assert got is None or isinstance(got, float | tuple)


@pytest.mark.parametrize('kind', [b'\x00\x00', b'\x00\x01', b'\x00\x06', b'\x00\x07', *OTHER,
                                  b'\x01\x01', b'\xff\xff'])
@given(body=st.binary(max_size=600))
@settings(max_examples=200, deadline=None)
def test_random_body_every_kind_never_raises(kind, body):
    for parse in PARSERS:
        got = parse(kind + b'\x00\x00' + body)
        assert got is None or isinstance(got, float | tuple)


def test_other_kinds_use_the_fallback_and_its_errors_are_rejections():
    data = b'\x00\x09\x00\x00' + b'\x00' * 60
    assert ros_wire.parse_float64(data) is None                     # no fallback
    assert ros_wire.parse_float64(data, lambda d: 1.5) == 1.5
    assert ros_wire.parse_twist(data, lambda d: 1 / 0) is None       # fallback raises
    assert ros_io.parse_twist(data[:9]) is None      # rclpy cannot read it: no exception
    assert ros_io.parse_float64(b'\x00\x0b\x00\x00\x01') is None
    assert ros_wire.parse_odometry(b'\x07\x07', lambda d: 1.0) is None   # not a known kind


@pytest.mark.parametrize(('kind', 'e', 'a'), KINDS, ids=KIND_IDS)
@given(frame_id=frames, stamp=stamps, vals=st.lists(doubles, min_size=6, max_size=6))
@fuzz
def test_parse_wrench_every_kind(kind, e, a, frame_id, stamp, vals):
    data = cdr_twist(kind, e, a, frame_id, vals, stamp)     # same layout as a WrenchStamped
    assert same(ros_wire.parse_wrench(data), (*stamp, *vals))
    for cut in (0, 7, len(data) - 1):
        assert ros_wire.parse_wrench(data[:cut]) is None


def test_parse_wrench_of_rclpy_and_of_our_writer():
    from geometry_msgs.msg import WrenchStamped

    m = WrenchStamped()
    m.header.frame_id = 'fl_contact'
    m.header.stamp.sec, m.header.stamp.nanosec = 9, 8
    m.wrench.force.x, m.wrench.torque.z = 1.5, -2.5
    assert ros_wire.parse_wrench(serialize_message(m)) == (9, 8, 1.5, 0.0, 0.0, 0.0, 0.0, -2.5)
    data = ros_wire.pack_wrench(ros_wire.wrench_struct('x'), b'x\x00', 1, 2, 1, 2, 3, 4, 5, 6)
    assert ros_wire.parse_wrench(data) == (1, 2, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0)


def test_wrench_layout_reads_back():
    from geometry_msgs.msg import WrenchStamped

    for fid in ('', 'W_contact', 'ü'):
        b = fid.encode() + b'\x00'
        data = ros_wire.pack_wrench(ros_wire.wrench_struct(fid), b, 3, 4, 1, 2, 3, 4, 5, 6)
        m = deserialize_message(data, WrenchStamped)
        assert m.header.frame_id == fid
        assert (m.wrench.force.x, m.wrench.torque.z) == (1.0, 6.0)


def test_ros_wire_imports_no_ros():
    code = ('import sys\n'
            "for m in ('rclpy', 'std_msgs', 'geometry_msgs', 'nav_msgs'): sys.modules[m] = None\n"
            'from pac2002_ros import ros_wire\n'
            "assert ros_wire.parse_float64(b'\\x00\\x01\\x00\\x00' + bytes(8)) == 0.0\n")
    subprocess.run([sys.executable, '-c', code], check=True, timeout=60)
