# Reference vehicle of `vehicle_sim`: a heavy rear-wheel-drive van (loaded).
# SI units; x forward, y left, z up. Same keys as vehicle_sedan.yaml.
name: van
mass: 2800.0
cg_to_front_axle: 1.55
cg_height: 0.80
inertia: [1300.0, 5800.0, 6200.0]
wheelbase: 3.4
track_front: 1.72
track_rear: 1.70
unsprung_mass: [55.0, 70.0]
wheel_inertia: [1.2, 1.4]
suspension:
  stiffness: [55000.0, 80000.0]
  damping: [5000.0, 6500.0]
  anti_roll: [60000.0, 30000.0]
steering:
  ratio: 18.0
  max_angle: 0.6
drive:
  layout: RWD
  max_torque: 5000.0
brakes:
  max_torque: 16000.0
  front_share: 0.6
  parking_torque: 4000.0
tires:                       # the packaged tire on every corner (the only one shipped today)
  fl: {file: '', side: left}
  fr: {file: '', side: right}
  rl: {file: '', side: left}
  rr: {file: '', side: right}
