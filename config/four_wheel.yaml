# The tire node for a four-wheel car (wheels fl fr rl rr), standard ROS 2 params file:
#   ros2 run pac2002_ros tire_node --ros-args --params-file <share>/pac2002_ros/config/four_wheel.yaml
#   python -m pac2002_ros.node --ros-args --params-file config/four_wheel.yaml
# Topics: fl/twist fl/load fl/camber fl/deflection -> fl/wrench fl/slip, and so on
# (or, with fl.input: hub, fl/odom -> fl/wrench; README "Wiring a simulator").
/**:
  ros__parameters:
    wheels: [fl, fr, rl, rr]
    tir_file: ''                    # '' = the packaged tire; or a path to your .tir
    transient_model: contact_mass
    turn_slip: false
    preset: mfeval
    rate_hz: 1000.0
    input_timeout: 0.5
    max_catchup: 0.1
    output_point: contact
    wrench_decimation: 1
    slip_decimation: 10
    road_height: 0.0                # hub input: the road plane z = road_height [m]
    fl:
      mu: 1.0                       # e.g. 0.5 for a wheel on a wet patch (mu-split)
      frame_id: ''                  # '' = fl_contact, or fl_wheel with wheel_center
      vertical: load
      input: road                   # road (W/twist, W/load, ...) | hub (W/odom)
      tir_file: ''                  # '' = the node's tir_file
      side: left                    # mirrored (spec 1.5) where it differs from TYRESIDE
    fr:
      mu: 1.0
      frame_id: ''
      vertical: load
      input: road                   # road (W/twist, W/load, ...) | hub (W/odom)
      tir_file: ''                  # '' = the node's tir_file
      side: right                   # mirrored (spec 1.5) where it differs from TYRESIDE
    rl:
      mu: 1.0
      frame_id: ''
      vertical: load
      input: road                   # road (W/twist, W/load, ...) | hub (W/odom)
      tir_file: ''                  # '' = the node's tir_file
      side: left                    # mirrored (spec 1.5) where it differs from TYRESIDE
    rr:
      mu: 1.0
      frame_id: ''
      vertical: load
      input: road                   # road (W/twist, W/load, ...) | hub (W/odom)
      tir_file: ''                  # '' = the node's tir_file
      side: right                   # mirrored (spec 1.5) where it differs from TYRESIDE
