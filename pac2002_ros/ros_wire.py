"""Wire formats of the tire node: bounds-checked readers and a writer of serialized (CDR) messages.

Pure functions over ``bytes``: no node state, no ROS import. The node subscribes raw and
reads the few fields it needs here (~1 µs a message instead of ~15 µs for building a message
object), and publishes its wrenches and slips as bytes packed here.

Encapsulation (OMG DDS-XTypes 1.3, 7.6.3.1.2; Fast CDR's ``EncodingAlgorithmFlag``): a 4-byte
header ``00 kind options options``, then the body; alignment counts from the end of that
header. Read here: ``CDR_BE``/``CDR_LE`` (kinds 0x00/0x01, XCDR1: 8-byte values aligned to 8)
and ``PLAIN_CDR2_BE``/``_LE`` (0x06/0x07, XCDR2: aligned to at most 4). The low bit of the
kind is the byte order (1 = little endian). The other kinds that a DDS may send
(``PL_CDR``, ``DELIMIT_CDR2``, ``PL_CDR2``: :data:`OTHER_KINDS`) are handed to an optional
``fallback`` (e.g. rclpy's deserializer, see ros_io.py); any exception the fallback raises is
a rejected message.

Contract of every reader: it checks the encapsulation, every length, every string length and
terminator before it reads, and returns ``None`` for anything it cannot read (never raises,
for any ``bytes``). Bytes after the last field are allowed (padding). A message that reads
is not checked for plausibility here: that is ros_io.WheelInputs' job.
"""

from collections.abc import Callable
import struct
from typing import Any, NamedTuple

__all__ = [
    'CDR_LE_HEADER', 'ENCAPSULATIONS', 'OTHER_KINDS', 'Odometry', 'float64_array_struct',
    'pack_wrench', 'parse_float64', 'parse_odometry', 'parse_twist', 'parse_wrench',
    'wrench_struct',
]

Fallback = Callable[[bytes], Any]

# kind bytes -> (struct byte order, alignment of 8-byte values)
ENCAPSULATIONS: dict[bytes, tuple[str, int]] = {
    b'\x00\x00': ('>', 8), b'\x00\x01': ('<', 8),     # CDR_BE, CDR_LE (XCDR1)
    b'\x00\x06': ('>', 4), b'\x00\x07': ('<', 4),     # PLAIN_CDR2_BE, _LE (XCDR2)
}
# valid kinds not read here: PL_CDR_BE/LE, DELIMIT_CDR2_BE/LE, PL_CDR2_BE/LE
OTHER_KINDS = frozenset({b'\x00\x02', b'\x00\x03', b'\x00\x08', b'\x00\x09',
                         b'\x00\x0a', b'\x00\x0b'})
_HEADER = 4                              # encapsulation header [bytes]
_UINT32 = {'<': struct.Struct('<I'), '>': struct.Struct('>I')}
_DOUBLE = {k: struct.Struct(e + 'd') for k, (e, _) in ENCAPSULATIONS.items()}
_TWIST = {k: struct.Struct(e + 'dd16xdd') for k, (e, _) in ENCAPSULATIONS.items()}
_WRENCH = {k: struct.Struct(e + '6d') for k, (e, _) in ENCAPSULATIONS.items()}
_STAMP = {k: struct.Struct(e + 'iI') for k, (e, _) in ENCAPSULATIONS.items()}
_POSE_TWIST = {k: struct.Struct(e + '7d288x6d') for k, (e, _) in ENCAPSULATIONS.items()}
_COVARIANCE = 36 * 8                     # a float64[36] covariance [bytes]


class Odometry(NamedTuple):
    """The fields of a nav_msgs/Odometry read by :func:`parse_odometry` (covariances skipped).

    Units as in the message: stamp [s] + [ns], position [m], orientation a quaternion
    (x, y, z, w; not normalised here), twist in the child frame [m/s], [rad/s].
    """

    sec: int
    nanosec: int
    frame_id: str
    child_frame_id: str
    px: float
    py: float
    pz: float
    qx: float
    qy: float
    qz: float
    qw: float
    vx: float
    vy: float
    vz: float
    wx: float
    wy: float
    wz: float


def _call(fallback: Fallback | None, data: bytes) -> Any:
    """`fallback(data)` for a kind not read here; None when absent or when it raises."""
    if fallback is None:
        return None
    try:
        return fallback(data)
    except Exception:   # the fallback's errors are rejected messages too
        return None


def _string_end(data: bytes, p: int, endian: str) -> int:
    """End offset of the CDR string whose uint32 length is at body offset `p`; -1 if invalid.

    A CDR string is its length n (including the terminating NUL, so n >= 1), then n bytes
    ending in NUL. `p` and the result count from the end of the encapsulation header.
    """
    start = _HEADER + p + 4
    if len(data) < start:
        return -1
    n = _UINT32[endian].unpack_from(data, _HEADER + p)[0]
    if n < 1 or len(data) < start + n or data[start + n - 1] != 0:
        return -1
    return p + 4 + n


def _align(p: int, a: int) -> int:
    """`p` rounded up to a multiple of `a`."""
    return (p + a - 1) // a * a


def parse_twist(data: bytes, fallback: Fallback | None = None
                ) -> tuple[float, float, float, float] | None:
    """Return (linear.x, linear.y, angular.y, angular.z) of a serialized TwistStamped.

    Parameters
    ----------
    data : bytes
        The serialized geometry_msgs/TwistStamped as received by a raw subscription.
    fallback : callable, optional
        Reader of the encapsulation kinds in :data:`OTHER_KINDS` (returns the same tuple).

    Returns
    -------
    tuple of float or None
        The four velocities [m/s, m/s, rad/s, rad/s]; None when `data` cannot be read.
    """
    kind = bytes(data[:2])
    enc = ENCAPSULATIONS.get(kind)
    if enc is None:
        return _call(fallback, data) if kind in OTHER_KINDS else None
    endian, align = enc
    p = _string_end(data, 8, endian)          # header.stamp (8 bytes), then frame_id
    if p < 0:
        return None
    p = _HEADER + _align(p, align)
    if len(data) < p + 48:
        return None
    return _TWIST[kind].unpack_from(data, p)


def parse_float64(data: bytes, fallback: Fallback | None = None) -> float | None:
    """Return the value of a serialized std_msgs/Float64.

    Parameters
    ----------
    data : bytes
        The serialized message.
    fallback : callable, optional
        Reader of the encapsulation kinds in :data:`OTHER_KINDS` (returns a float).

    Returns
    -------
    float or None
        The value (not checked for finiteness); None when `data` cannot be read.
    """
    kind = bytes(data[:2])
    unpack = _DOUBLE.get(kind)
    if unpack is None:
        return _call(fallback, data) if kind in OTHER_KINDS else None
    if len(data) < _HEADER + 8:
        return None
    return unpack.unpack_from(data, _HEADER)[0]


def _read_string(data: bytes, p: int, endian: str) -> tuple[str, int] | None:
    """(text, end) of the CDR string at body offset `p`; None if invalid or not UTF-8."""
    end = _string_end(data, p, endian)
    if end < 0:
        return None
    raw = data[_HEADER + p + 4:_HEADER + end - 1]
    try:
        return bytes(raw).decode('utf-8'), end
    except UnicodeDecodeError:
        return None


def parse_odometry(data: bytes, fallback: Fallback | None = None) -> Odometry | None:
    """Return the fields of a serialized nav_msgs/Odometry.

    Layout: header (stamp int32 sec, uint32 nanosec; string frame_id), string
    child_frame_id, pose (position 3 doubles, orientation x y z w), pose covariance
    (36 doubles, skipped), twist (linear 3, angular 3 doubles), twist covariance (36 doubles,
    skipped; its length is checked).

    Parameters
    ----------
    data : bytes
        The serialized message.
    fallback : callable, optional
        Reader of the encapsulation kinds in :data:`OTHER_KINDS` (returns an Odometry).

    Returns
    -------
    Odometry or None
        The fields; None when `data` cannot be read (or a frame id is not UTF-8).
    """
    kind = bytes(data[:2])
    enc = ENCAPSULATIONS.get(kind)
    if enc is None:
        return _call(fallback, data) if kind in OTHER_KINDS else None
    endian, align = enc
    if len(data) < _HEADER + 8:
        return None
    sec, nanosec = _STAMP[kind].unpack_from(data, _HEADER)
    s = _read_string(data, 8, endian)
    if s is None:
        return None
    frame_id, p = s
    s = _read_string(data, _align(p, 4), endian)
    if s is None:
        return None
    child_frame_id, p = s
    p = _HEADER + _align(p, align)
    if len(data) < p + _POSE_TWIST[kind].size + _COVARIANCE:
        return None
    return Odometry(sec, nanosec, frame_id, child_frame_id,
                    *_POSE_TWIST[kind].unpack_from(data, p))


def parse_wrench(data: bytes, fallback: Fallback | None = None
                 ) -> tuple[int, int, float, float, float, float, float, float] | None:
    """Return (sec, nanosec, Fx, Fy, Fz, Mx, My, Mz) of a serialized WrenchStamped.

    Parameters
    ----------
    data : bytes
        The serialized geometry_msgs/WrenchStamped (e.g. the node's W/wrench, raw).
    fallback : callable, optional
        Reader of the encapsulation kinds in :data:`OTHER_KINDS` (returns the same tuple).

    Returns
    -------
    tuple or None
        header.stamp and the wrench [N, N m]; None when `data` cannot be read.
    """
    kind = bytes(data[:2])
    enc = ENCAPSULATIONS.get(kind)
    if enc is None:
        return _call(fallback, data) if kind in OTHER_KINDS else None
    endian, align = enc
    p = _string_end(data, 8, endian)
    if p < 0:
        return None
    p = _HEADER + _align(p, align)
    if len(data) < p + 48:
        return None
    return (*_STAMP[kind].unpack_from(data, _HEADER), *_WRENCH[kind].unpack_from(data, p))


def wrench_struct(frame_id: str) -> struct.Struct:
    """XCDR1 little-endian layout of a geometry_msgs/WrenchStamped with this frame_id.

    Fields: encapsulation header, stamp (int32 sec, uint32 nanosec), frame_id (uint32 length
    with the NUL, the UTF-8 bytes, NUL), zero padding to 8, force xyz, torque xyz.
    """
    n = len(frame_id.encode('utf-8')) + 1                          # with the NUL
    return struct.Struct(f'<4siII{n}s{-(12 + n) % 8}x6d')


def float64_array_struct(label: str, n: int) -> struct.Struct:
    """XCDR1 little-endian layout of a std_msgs/Float64MultiArray of `n` values, one dimension.

    Fields: encapsulation header; layout.dim (uint32 count, then the one
    MultiArrayDimension: label as a CDR string, zero padding to 4, uint32 size, uint32
    stride); uint32 layout.data_offset; data (uint32 count, zero padding to 8, `n` doubles).
    Packed as ``pack(CDR_LE_HEADER, 1, len(label) + 1, label + NUL, size, stride,
    data_offset, n, *values)``.
    """
    m = len(label.encode('utf-8')) + 1                             # with the NUL
    pad4 = -(8 + m) % 4
    pad8 = -(8 + m + pad4 + 16) % 8
    return struct.Struct(f'<4sII{m}s{pad4}xIIII{pad8}x{n}d')


CDR_LE_HEADER = b'\x00\x01\x00\x00'   # encapsulation header of what we write


def pack_wrench(layout: struct.Struct, frame_id: bytes, sec: int, nanosec: int,
                *values: float) -> bytes:
    """Serialize one WrenchStamped (`layout` from :func:`wrench_struct` of `frame_id`).

    Parameters
    ----------
    layout : struct.Struct
        ``wrench_struct(frame_id)``.
    frame_id : bytes
        The frame id, UTF-8 with its terminating NUL.
    sec, nanosec : int
        header.stamp.
    *values : float
        Fx, Fy, Fz [N], Mx, My, Mz [N m].

    Returns
    -------
    bytes
        The CDR_LE message.
    """
    return layout.pack(CDR_LE_HEADER, sec, nanosec, len(frame_id), frame_id, *values)
