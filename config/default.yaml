# Parameters of the PAC2002 tire node, one wheel (standard ROS 2 params file):
#   ros2 run pac2002_ros tire_node --ros-args --params-file <share>/pac2002_ros/config/default.yaml
#   python -m pac2002_ros.node --ros-args --params-file config/default.yaml
# Every value below is the node's built-in default; README "ROS 2 node" documents them.
/**:
  ros__parameters:
    wheels: [wheel]                 # read-only; topics <wheel>/twist, /load, ... /wrench, /slip
    tir_file: ''                    # '' = the packaged tire (pac2002_235_60R16.tir)
    transient_model: contact_mass   # steady_state | stretched_string | contact_mass
    turn_slip: false
    preset: mfeval                  # mfeval | pac2002
    rate_hz: 1000.0                 # read-only [Hz]
    input_timeout: 0.5              # [s]; 0 = inputs never go stale
    max_catchup: 0.1                # [s] longest clock gap integrated in one callback
    output_point: contact           # contact | wheel_center
    wrench_decimation: 1            # publish every N-th step's wrench; the model steps all
    slip_decimation: 10             # W/slip with every 10th wrench; 1 = all, 0 = none
    road_height: 0.0                # [m] hub input: the road is z = road_height, normal +z
    wheel:
      mu: 1.0                       # multiplies LMUX and LMUY of this wheel
      frame_id: ''                  # '' = wheel_contact (wheel_wheel at the wheel centre)
      vertical: load                # load (W/load) | deflection (W/deflection)
      input: road                   # read-only; road (W/twist, W/load, ...) | hub (W/odom)
      tir_file: ''                  # '' = the node's tir_file
      side: ''                      # left | right ('' = the file's TYRESIDE, no mirroring)
    # scaling:                      # scale factors over the .tir's values (default: the file's)
    #   LMUX: 1.0
    #   LMUY: 1.0
