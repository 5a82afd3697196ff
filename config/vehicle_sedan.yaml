# Reference vehicle of `vehicle_sim` (README "Closed loop"): a mid-size front-wheel-drive sedan.
# SI units throughout; x forward, y left, z up (ISO 8855). Read by pac2002_ros/vehicle/config.py.
name: sedan
mass: 1500.0                 # total [kg], unsprung masses included
cg_to_front_axle: 0.95       # a [m] (65 % of the weight on the front axle)
cg_height: 0.55              # above the road at static ride height [m]
inertia: [550.0, 2400.0, 2500.0]   # Ixx Iyy Izz of the whole car about its CG [kg m²]
wheelbase: 2.7               # [m]
track_front: 1.56            # [m]
track_rear: 1.56             # [m]
unsprung_mass: [40.0, 40.0]  # per corner, front / rear (wheel included) [kg]
wheel_inertia: [0.9, 0.9]    # spin inertia per wheel, front / rear [kg m²]
suspension:
  stiffness: [30000.0, 28000.0]   # per corner, front / rear [N/m]
  damping: [3000.0, 2800.0]       # per corner [N s/m]
  anti_roll: [70000.0, 35000.0]   # roll stiffness added by the bars, per axle [N m/rad]
steering:
  ratio: 16.0                # steering wheel angle / road wheel angle [-]
  max_angle: 0.6             # road wheel limit [rad]
drive:
  layout: FWD                # FWD | RWD | AWD (AWD: 50/50)
  max_torque: 3000.0         # at the wheels, all driven wheels together [N m]
brakes:
  max_torque: 9000.0         # service brakes, all four wheels together [N m]
  front_share: 0.65          # brake balance: front axle's share of the brake torque [-]
  parking_torque: 2500.0     # holding limit of the parking brake, per wheel [N m]
tires:                       # tire file per wheel: '' = the packaged default, a path or a name
  fl: {file: '', side: left}
  fr: {file: '', side: right}
  rl: {file: '', side: left}
  rr: {file: '', side: right}
