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
from collections.abc import Sequence
import math

from geometry_msgs.msg import TwistStamped, WrenchStamped
import numpy as np
import numpy.typing as npt
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from std_msgs.msg import Float64, Float64MultiArray, MultiArrayDimension

from pac2002_ros import ros_wire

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

# Plausibility limits of the inputs (beyond them a message is rejected, see WheelInputs).
MAX_SPEED = 1000.0          # |Vx|, |Vy| [m/s]
MAX_SPIN = 1.0e4            # |Ω| [rad/s]
MAX_YAW_RATE = 1.0e3        # |ψ̇| [rad/s]
MAX_CAMBER = 0.5 * math.pi  # |γ| [rad], exclusive
MAX_LOAD = 1.0e7            # Fz [N]
MAX_DEFLECTION = 10.0       # |ρ| [m]
RATE_WINDOW_NS = 100_000_000  # longest message gap used for the deflection rate [ns]

# Rejection reasons returned by the WheelInputs setters (None = accepted).
NOT_FINITE = 'not finite'
OUT_OF_RANGE = 'out of range'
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


def _finite(*values: float) -> bool:
    """Return True when every value is a finite float."""
    return all(math.isfinite(v) for v in values)


class WheelInputs:
    """Latest accepted inputs of N wheels (zero-order hold): lists of N floats.

    A message is accepted only when every field it carries is finite and within the
    plausibility limits of this module; a rejected message changes nothing (the last good
    values and their receive times stay). A negative load is a lifted wheel and is stored as
    0 N. Receive times are node-clock nanoseconds; 0 means "never received".

    Parameters
    ----------
    n : int
        Number of wheels.
    """

    def __init__(self, n: int) -> None:
        self.n = n
        self.Vx = [0.0] * n          # [m/s]
        self.Vy = [0.0] * n          # [m/s]
        self.omega = [0.0] * n       # [rad/s]
        self.yaw_rate = [0.0] * n    # [rad/s]
        self.gamma = [0.0] * n       # [rad], 0 until received
        self.Fz = [0.0] * n          # [N]
        self.rho = [0.0] * n         # [m]
        self.rho_dot = [0.0] * n     # [m/s], from consecutive deflection messages
        self.twist_ns = [0] * n
        self.load_ns = [0] * n
        self.deflection_ns = [0] * n

    def set_twist(self, i: int, vx: float, vy: float, om: float, yr: float, now_ns: int
                  ) -> str | None:
        """Store wheel `i`'s Vx, Vy [m/s], Ω, ψ̇ [rad/s]; return a rejection reason or None."""
        if not _finite(vx, vy, om, yr):
            return NOT_FINITE
        if abs(vx) > MAX_SPEED or abs(vy) > MAX_SPEED or abs(om) > MAX_SPIN \
                or abs(yr) > MAX_YAW_RATE:
            return OUT_OF_RANGE
        self.Vx[i] = vx
        self.Vy[i] = vy
        self.omega[i] = om
        self.yaw_rate[i] = yr
        self.twist_ns[i] = now_ns
        return None

    def set_load(self, i: int, value: float, now_ns: int) -> str | None:
        """Store wheel `i`'s load Fz [N] (< 0 stored as 0: lifted); return a reason or None."""
        if not math.isfinite(value):
            return NOT_FINITE
        if value > MAX_LOAD:
            return OUT_OF_RANGE
        self.Fz[i] = value if value > 0.0 else 0.0   # spec §1.1: negative load -> 0
        self.load_ns[i] = now_ns
        return None

    def set_camber(self, i: int, value: float) -> str | None:
        """Store wheel `i`'s inclination γ [rad]; return a rejection reason or None."""
        if not math.isfinite(value):
            return NOT_FINITE
        if not abs(value) < MAX_CAMBER:
            return OUT_OF_RANGE
        self.gamma[i] = value
        return None

    def set_deflection(self, i: int, value: float, now_ns: int) -> str | None:
        """Store wheel `i`'s tire deflection ρ [m]; return a rejection reason or None.

        The rate ρ̇ is the difference quotient over the receive times of two consecutive
        accepted messages (0 when the previous one is older than RATE_WINDOW_NS; kept when
        both arrive at the same clock time, e.g. within one /clock tick).
        """
        if not math.isfinite(value):
            return NOT_FINITE
        if abs(value) > MAX_DEFLECTION:
            return OUT_OF_RANGE
        gap = now_ns - self.deflection_ns[i]
        if self.deflection_ns[i] == 0 or gap > RATE_WINDOW_NS or gap < 0:
            self.rho_dot[i] = 0.0
        elif gap > 0:
            self.rho_dot[i] = (value - self.rho[i]) * 1e9 / gap
        self.rho[i] = value
        self.deflection_ns[i] = now_ns
        return None


def slip_layout(msg: Float64MultiArray) -> None:
    """Give `msg` the W/slip layout: one dimension labelled with the entry names."""
    msg.layout.dim = [MultiArrayDimension(
        label=','.join(SLIP_LABELS), size=len(SLIP_LABELS), stride=len(SLIP_LABELS))]
    msg.layout.data_offset = 0


class WheelOutputs:
    """Preallocated W/wrench and W/slip messages of N wheels, filled every step.

    Wrenches are serialized here (struct.pack of the CDR layout, ~2 µs) and published as
    bytes, which costs a quarter of filling and converting a WrenchStamped. The layout is
    checked once against the middleware's own deserializer; if it does not read it back
    exactly, message objects are published instead (``raw`` False).

    Parameters
    ----------
    frame_ids : Sequence[str]
        header.frame_id of each wheel's messages.
    """

    def __init__(self, frame_ids: Sequence[str]) -> None:
        self.wrench = [WrenchStamped() for _ in frame_ids]
        self.slip = [Float64MultiArray() for _ in frame_ids]
        for w, s in zip(self.wrench, self.slip, strict=True):
            slip_layout(s)
            s.data = array('d', [0.0] * len(SLIP_LABELS))
            w.header.stamp.sec = 0  # touch: builds the nested objects once
        self.raw = False
        self.set_frames(frame_ids)

    def set_frames(self, frame_ids: Sequence[str]) -> None:
        """Set header.frame_id of every wheel's messages (and re-check the raw layout)."""
        for w, f in zip(self.wrench, frame_ids, strict=True):
            w.header.frame_id = f
        self._packers = [(ros_wire.wrench_struct(f).pack, f.encode('utf-8') + b'\x00')
                         for f in frame_ids]
        self.raw = all(self._raw_ok(i, f) for i, f in enumerate(frame_ids))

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

    def fill_slip(self, i: int, values: Sequence[float]) -> Float64MultiArray:
        """Write the SLIP_LABELS values of wheel `i` into its slip message and return it."""
        s = self.slip[i]
        s.data = array('d', values)
        return s


def to_wheel_center(Fx: float, Fy: float, Mx: float, My: float, Rl: float
                    ) -> tuple[float, float]:
    """Transfer Mx, My from the contact point C to the wheel centre (Rl above C along z_W).

    M_centre = M_C + r × F with r = C - centre = (0, 0, -Rl):  Mx + Rl·Fy,  My - Rl·Fx
    (Mz is unchanged; spec §1.1 axes).

    Parameters
    ----------
    Fx, Fy : float
        Longitudinal and lateral force at C [N].
    Mx, My : float
        Overturning and rolling-resistance moment at C [N m].
    Rl : float
        Loaded radius [m].

    Returns
    -------
    tuple of float
        (Mx, My) about the wheel centre [N m].
    """
    return Mx + Rl * Fy, My - Rl * Fx
