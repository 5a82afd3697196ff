"""Messages <-> arrays for the tire node: topic names, QoS, frames, signs and input checks.

The only place (with node.py and demo.py) that touches ``*_msgs``. Every convention is fixed
here, once (STYLE §4 "conventions fixed at call sites"):

* Frames: all wheel quantities are in the wheel's road-plane frame, REP-103 = ISO-W (x forward
  along the wheel heading, y left, z up; spec §1.1). ``W/twist``: linear.x = Vx, linear.y = Vy
  [m/s] (wheel-centre velocity), angular.y = Ω [rad/s] (wheel spin, > 0 rolling forward),
  angular.z = ψ̇ [rad/s] (yaw rate). ``W/load`` = Fz [N] (>= 0 in contact), ``W/camber`` = γ
  [rad], ``W/deflection`` = ρ [m].
* Output: ``W/wrench`` = forces and moments acting on the tire, ISO-W axes, at the contact
  point C or (``output_point = wheel_center``) at the wheel centre, Rl above C along z.
* QoS: inputs are subscribed best effort (a best-effort reader matches reliable and
  best-effort writers alike: sensor-data and default publishers both connect); outputs are
  published reliable, keep-last, small depth (matches reliable and best-effort readers).
"""

from array import array
from collections.abc import Callable, Sequence

from geometry_msgs.msg import TwistStamped, WrenchStamped
import numpy as np
import numpy.typing as npt
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from std_msgs.msg import Float64, Float64MultiArray, MultiArrayDimension

from pac2002_ros import ros_wire
from pac2002_ros.wheel_inputs import (  # noqa: F401  (moved there; re-exported: node, tests)
    MAX_CAMBER,
    MAX_DEFLECTION,
    MAX_LOAD,
    MAX_SPEED,
    MAX_SPIN,
    MAX_YAW_RATE,
    NOT_FINITE,
    OUT_OF_RANGE,
    RATE_WINDOW_NS,
    WheelInputs,
)
from pac2002_ros.wheels import to_wheel_center  # noqa: F401  (moved there; re-exported)

Array = npt.NDArray[np.float64]
_CDR_LE = ros_wire.CDR_LE_HEADER

# Relative topic names under each wheel name W (public contract: README "ROS 2 node").
TOPIC_TWIST = 'twist'
TOPIC_LOAD = 'load'
TOPIC_CAMBER = 'camber'
TOPIC_DEFLECTION = 'deflection'
TOPIC_WRENCH = 'wrench'
TOPIC_SLIP = 'slip'
INPUT_TOPICS = (TOPIC_TWIST, TOPIC_LOAD, TOPIC_CAMBER, TOPIC_DEFLECTION)
OUTPUT_TOPICS = (TOPIC_WRENCH, TOPIC_SLIP)

# W/slip entries, in order (units: -, rad, 1/m, -, rad, m, m).
SLIP_LABELS = ('kappa', 'alpha', 'phit', 'kappa_t', 'alpha_t', 'Re', 'Rl')

OUTPUT_POINTS = ('contact', 'wheel_center')

INPUT_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=5,
    reliability=ReliabilityPolicy.BEST_EFFORT, durability=DurabilityPolicy.VOLATILE)
OUTPUT_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=10,
    reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)

# Rejection reason of a serialized message that cannot be read (the WheelInputs setters'
# reasons and plausibility limits are in wheel_inputs.py).
UNREADABLE = 'unreadable (malformed serialized message)'

__all__ = [
    'INPUT_QOS', 'INPUT_TOPICS', 'OUTPUT_POINTS', 'OUTPUT_QOS', 'OUTPUT_TOPICS', 'SLIP_LABELS',
    'TOPIC_CAMBER', 'TOPIC_DEFLECTION', 'TOPIC_LOAD', 'TOPIC_SLIP', 'TOPIC_TWIST',
    'TOPIC_WRENCH', 'UNREADABLE', 'Float64', 'Float64MultiArray', 'TwistStamped', 'WheelInputs',
    'WheelOutputs', 'WrenchStamped', 'parse_float64', 'parse_twist', 'slip_layout',
    'wheel_topic',
]


# Serialized (CDR) inputs: ros_wire reads the few fields the node needs; the encapsulation
# kinds it does not read itself go to rclpy's deserializer (errors there: rejected too).
def _rclpy_twist(data: bytes) -> tuple[float, float, float, float]:
    t = deserialize_message(data, TwistStamped).twist
    return t.linear.x, t.linear.y, t.angular.y, t.angular.z


def _rclpy_float64(data: bytes) -> float:
    return float(deserialize_message(data, Float64).data)


def parse_twist(data: bytes) -> tuple[float, float, float, float] | None:
    """Return (linear.x, linear.y, angular.y, angular.z) of a serialized TwistStamped or None.

    :func:`pac2002_ros.ros_wire.parse_twist` with rclpy's deserializer as the fallback.
    """
    return ros_wire.parse_twist(data, _rclpy_twist)


def parse_float64(data: bytes) -> float | None:
    """Return the value of a serialized std_msgs/Float64, or None (ros_wire.parse_float64)."""
    return ros_wire.parse_float64(data, _rclpy_float64)


def wheel_topic(wheel: str, topic: str) -> str:
    """Return the relative topic name ``<wheel>/<topic>``."""
    return f'{wheel}/{topic}'


def slip_layout(msg: Float64MultiArray) -> None:
    """Give `msg` the W/slip layout: one dimension labelled with the entry names."""
    msg.layout.dim = [MultiArrayDimension(
        label=','.join(SLIP_LABELS), size=len(SLIP_LABELS), stride=len(SLIP_LABELS))]
    msg.layout.data_offset = 0


class WheelOutputs:
    """Preallocated W/wrench and W/slip messages of N wheels, filled every step.

    Wrenches and slips are serialized here (struct.pack of the CDR layout, ~2 µs) and
    published as bytes, which costs a quarter of filling and converting a message object.
    The layouts are checked once against the middleware's own deserializer; if it does not
    read them back exactly, message objects are published instead (``raw`` False).

    Parameters
    ----------
    frame_ids : Sequence[str]
        header.frame_id of each wheel's messages.

    Attributes
    ----------
    write : list of callable
        Per wheel ``write(sec, nanosec, Fx, Fy, Fz, Mx, My, Mz)``: :meth:`fill_wrench` of
        that wheel without its per-call lookups (the node's hot path; rebuilt by
        :meth:`set_frames`).
    """

    def __init__(self, frame_ids: Sequence[str]) -> None:
        self.wrench = [WrenchStamped() for _ in frame_ids]
        self.slip = [Float64MultiArray() for _ in frame_ids]
        for w, s in zip(self.wrench, self.slip, strict=True):
            slip_layout(s)
            s.data = array('d', [0.0] * len(SLIP_LABELS))
            w.header.stamp.sec = 0  # touch: builds the nested objects once
        self.raw = False
        label, n = ','.join(SLIP_LABELS), len(SLIP_LABELS)
        self._slip_pack = ros_wire.float64_array_struct(label, n).pack
        text = label.encode('utf-8') + b'\x00'
        # encapsulation, one dimension (label, size, stride), data_offset 0, n values
        self._slip_head = (_CDR_LE, 1, len(text), text, n, n, 0, n)
        self.raw_slip = self._slip_raw_ok()
        self.set_frames(frame_ids)

    def set_frames(self, frame_ids: Sequence[str]) -> None:
        """Set header.frame_id of every wheel's messages (and re-check the raw layout)."""
        for w, f in zip(self.wrench, frame_ids, strict=True):
            w.header.frame_id = f
        self._packers = [(ros_wire.wrench_struct(f).pack, f.encode('utf-8') + b'\x00')
                         for f in frame_ids]
        self.raw = all(self._raw_ok(i, f) for i, f in enumerate(frame_ids))
        self.write = [self._writer(i) for i in range(len(frame_ids))]

    def _writer(self, i: int) -> Callable[..., WrenchStamped | bytes]:
        """Wheel `i`'s entry of :attr:`write`."""
        if not self.raw:
            fill = self.fill_wrench

            def write_msg(sec: int, nanosec: int, Fx: float, Fy: float, Fz: float, Mx: float,
                          My: float, Mz: float) -> WrenchStamped:
                return fill(i, sec, nanosec, Fx, Fy, Fz, Mx, My, Mz)
            return write_msg
        pack, fid = self._packers[i]
        n = len(fid)

        def write(sec: int, nanosec: int, Fx: float, Fy: float, Fz: float, Mx: float,
                  My: float, Mz: float) -> bytes:
            return pack(_CDR_LE, sec, nanosec, n, fid, Fx, Fy, Fz, Mx, My, Mz)
        return write

    def _raw_ok(self, i: int, frame_id: str) -> bool:
        """Return True when the middleware reads our bytes back as the message they encode."""
        vals = (1.5, -2.25, 3.0e3, -4.0, 5.5, -6.75)
        try:
            m = deserialize_message(self._pack(i, 7, 123456789, *vals), WrenchStamped)
        except Exception:   # any failure: publish message objects
            return False
        f, t = m.wrench.force, m.wrench.torque
        return (m.header.frame_id == frame_id and m.header.stamp.sec == 7
                and m.header.stamp.nanosec == 123456789
                and (f.x, f.y, f.z, t.x, t.y, t.z) == vals)

    def _slip_raw_ok(self) -> bool:
        """Return True when the middleware reads our slip bytes back exactly.

        That is: as a message of :func:`slip_layout` with the values they encode.
        """
        vals = tuple(0.5 * k - 1.25 for k in range(len(SLIP_LABELS)))
        ref = Float64MultiArray()
        slip_layout(ref)
        try:
            m = deserialize_message(self._slip_pack(*self._slip_head, *vals),
                                    Float64MultiArray)
        except Exception:   # any failure: publish message objects
            return False
        return m.layout == ref.layout and tuple(m.data) == vals

    def _pack(self, i: int, sec: int, nanosec: int, *values: float) -> bytes:
        pack, fid = self._packers[i]
        return pack(_CDR_LE, sec, nanosec, len(fid), fid, *values)

    def fill_wrench(self, i: int, sec: int, nanosec: int, Fx: float, Fy: float, Fz: float,
                    Mx: float, My: float, Mz: float) -> WrenchStamped | bytes:
        """Wheel `i`'s wrench (stamp, forces [N], moments [N m]) ready to publish."""
        if self.raw:
            pack, fid = self._packers[i]
            return pack(_CDR_LE, sec, nanosec, len(fid), fid, Fx, Fy, Fz, Mx, My, Mz)
        w = self.wrench[i]
        st = w.header.stamp
        st.sec = sec
        st.nanosec = nanosec
        f, m = w.wrench.force, w.wrench.torque
        f.x = Fx
        f.y = Fy
        f.z = Fz
        m.x = Mx
        m.y = My
        m.z = Mz
        return w

    def fill_slip(self, i: int, values: Sequence[float]) -> Float64MultiArray | bytes:
        """Wheel `i`'s slip message with the SLIP_LABELS `values`, ready to publish."""
        if self.raw_slip:
            return self._slip_pack(*self._slip_head, *values)
        s = self.slip[i]
        s.data = array('d', values)
        return s
