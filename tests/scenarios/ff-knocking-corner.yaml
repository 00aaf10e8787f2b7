name: ff-knocking-corner
tier: free-field
description: Someone trapped in a corner void knocks on a pipe; the robot works along two walls towards
  them.
seed: 102
sample_rate_hz: 48000
speed_of_sound_m_s: 343.0
room:
  size_m: [8.0, 6.0]
  ladar_map: true
noise: {floor_dbfs: -75.0}
sources:
- {id: k1, kind: knocking, x_m: 6.8, y_m: 4.9, level_dbfs: -34.0}
robots:
- id: r1
  mic_spacing_m: 0.2
  route:
  - stop: {x_m: 3.2, y_m: 1.8, yaw_rad: 0.35, listen_s: 2.0}
  - stop: {x_m: 4.8, y_m: 1.5, yaw_rad: -0.19, listen_s: 2.0}
  - stop: {x_m: 6.4, y_m: 1.8, yaw_rad: 0.19, listen_s: 2.0}
  - stop: {x_m: 6.9, y_m: 3.4, yaw_rad: 1.27, listen_s: 2.0}
  - stop: {x_m: 4.6, y_m: 4.4, yaw_rad: 2.73, listen_s: 2.0}
  - stop: {x_m: 3.0, y_m: 4.8, yaw_rad: 2.9, listen_s: 2.0}
