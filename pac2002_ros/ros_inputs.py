"""The tire node's input subscriptions: serialized messages read, checked and held.

ROS glue, a part of :class:`pac2002_ros.node.TireNode` (a mixin of it, one job: the inputs).
Every input is subscribed raw (serialized): ros_wire.py reads the few fields needed (~1 µs,
bounds-checked; the encapsulation kinds it leaves go to rclpy's deserializer), the
wheel_inputs.WheelInputs setters check and hold them (road input: ``W/twist``, ``W/load``,
``W/camber``, ``W/deflection``), and wheels.TireWheels.take_odom does the hub input
(``W/odom``). A message that cannot be read, or is refused, is counted and reported
(throttled) and changes nothing. The outermost layer of every callback logs and runs on.

Uses of the node: ``_cfg``, ``_wheels``, ``_inputs``, ``_rx_ns``, ``stats``,
``_wheel_rejected``, ``_hub_frame``, ``_out``, ``_frames``, ``_warn``, ``_failed``,
``_now_ns``, ``create_subscription``.
"""

from collections.abc import Callable
from typing import Any

from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message

from pac2002_ros import ros_io, ros_wire
from pac2002_ros.ros_io import (
    INPUT_QOS,
    TOPIC_CAMBER,
    TOPIC_DEFLECTION,
    TOPIC_LOAD,
    TOPIC_TWIST,
    UNREADABLE,
    wheel_topic,
)

TOPIC_ODOM = 'odom'                  # hub input: W/odom (nav_msgs/Odometry)

__all__ = ['TOPIC_ODOM', 'InputCallbacks']


def _rclpy_odometry(data: bytes) -> ros_wire.Odometry:
    """Read an Odometry with rclpy (the kinds ros_wire leaves to it, ros_wire.OTHER_KINDS)."""
    m = deserialize_message(data, Odometry)
    p, q = m.pose.pose.position, m.pose.pose.orientation
    v, w = m.twist.twist.linear, m.twist.twist.angular
    return ros_wire.Odometry(m.header.stamp.sec, m.header.stamp.nanosec, m.header.frame_id,
                             m.child_frame_id, p.x, p.y, p.z, q.x, q.y, q.z, q.w,
                             v.x, v.y, v.z, w.x, w.y, w.z)


class InputCallbacks:
    """The input subscriptions of the tire node (module docstring)."""

    def _subscribe_inputs(self, cfg: Any) -> None:
        """Subscribe every wheel's inputs: W/odom (hub) or the four road-input topics."""
        for i, w in enumerate(cfg.wheels):
            if cfg.input[i] == 'hub':   # the wheel body's pose and twist (README)
                self.create_subscription(Odometry, wheel_topic(w, TOPIC_ODOM),
                                         self._odom_cb(i), INPUT_QOS, raw=True)
                continue
            # raw (serialized) inputs: ros_wire reads the few doubles needed (~1 µs)
            for msg_type, topic, cb in (
                    (ros_io.TwistStamped, TOPIC_TWIST, self._twist_cb(i)),
                    (ros_io.Float64, TOPIC_LOAD, self._load_cb(i)),
                    (ros_io.Float64, TOPIC_CAMBER, self._camber_cb(i)),
                    (ros_io.Float64, TOPIC_DEFLECTION, self._deflection_cb(i))):
                self.create_subscription(msg_type, wheel_topic(w, topic), cb, INPUT_QOS,
                                         raw=True)

    def _rejected(self, i: int, topic: str, reason: str, value: Any) -> None:
        """Count and report a rejected input message (throttled)."""
        self.stats['rejected'] += 1
        self._wheel_rejected[i] += 1
        self._warn('in:' + topic, i, f'{wheel_topic(self._cfg.wheels[i], topic)}: {reason} '
                   f'({value}); message ignored, last good value kept')

    def _input_cb(self, i: int, topic: str, parse: Callable[[bytes], Any],
                  store: Callable[[int, Any], str | None], show: Callable[[Any], str]
                  ) -> Callable[[bytes], None]:
        """Raw subscription callback: read (ros_wire), check and store (WheelInputs)."""
        rejected = self._rejected

        def cb(data: bytes) -> None:
            try:
                v = parse(data)
                if v is None:
                    rejected(i, topic, UNREADABLE, f'{len(data)} bytes')
                    return
                reason = store(i, v)
                if reason is not None:
                    rejected(i, topic, reason, show(v))
            except Exception as err:   # the outermost layer: log and run on
                self._failed(f'{wheel_topic(self._cfg.wheels[i], topic)} callback', err)
        return cb

    def _twist_cb(self, i: int) -> Callable[[bytes], None]:
        set_twist = self._inputs.set_twist
        return self._input_cb(i, TOPIC_TWIST, ros_io.parse_twist,
                              lambda i, v: set_twist(i, *v, self._rx_ns),
                              lambda v: 'Vx={} Vy={} Ω={} ψ̇={}'.format(*v))

    def _load_cb(self, i: int) -> Callable[[bytes], None]:
        set_load = self._inputs.set_load
        return self._input_cb(i, TOPIC_LOAD, ros_io.parse_float64,
                              lambda i, v: set_load(i, v, self._rx_ns), lambda v: f'Fz={v} N')

    def _camber_cb(self, i: int) -> Callable[[bytes], None]:
        return self._input_cb(i, TOPIC_CAMBER, ros_io.parse_float64, self._inputs.set_camber,
                              lambda v: f'γ={v} rad')

    def _deflection_cb(self, i: int) -> Callable[[bytes], None]:
        set_deflection = self._inputs.set_deflection   # the true clock: the rate needs it
        return self._input_cb(i, TOPIC_DEFLECTION, ros_io.parse_float64,
                              lambda i, v: set_deflection(i, v, max(self._now_ns(), 1)),
                              lambda v: f'ρ={v} m')

    def _odom_cb(self, i: int) -> Callable[[bytes], None]:
        def cb(data: bytes) -> None:
            try:
                self._take_odom(i, data)
            except Exception as err:   # the outermost layer: log and run on
                self._failed(f'{wheel_topic(self._cfg.wheels[i], TOPIC_ODOM)} callback', err)
        return cb

    def _take_odom(self, i: int, data: bytes) -> None:
        """Read W/odom and hold the wheel's tire inputs (wheels.TireWheels.take_odom)."""
        o = ros_wire.parse_odometry(data, _rclpy_odometry)
        if o is None:   # unreadable bytes: a rejected message
            self._rejected(i, TOPIC_ODOM, UNREADABLE, f'{len(data)} bytes')
            return
        bad = self._wheels.take_odom(i, (o.px, o.py, o.pz), (o.qx, o.qy, o.qz, o.qw),
                                     (o.vx, o.vy, o.vz), (o.wx, o.wy, o.wz), self._rx_ns)
        if bad is not None:
            self._rejected(i, TOPIC_ODOM, bad.reason, bad.value)
            return
        if o.frame_id != self._hub_frame[i]:
            self._hub_frame[i] = o.frame_id
            self._out.set_frames(self._frames(self._cfg))
