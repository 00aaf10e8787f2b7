name: ff-whistle-drive
tier: free-field
description: A whistle heard while the robot drives a listening leg through the arena, between four stops.
seed: 104
sample_rate_hz: 48000
speed_of_sound_m_s: 343.0
room:
  size_m: [9.0, 7.0]
noise: {floor_dbfs: -75.0}
sources:
- {id: w1, kind: whistle, x_m: 5.5, y_m: 4.0, level_dbfs: -30.0}
robots:
- id: r1
  mic_spacing_m: 0.2
  route:
  - stop: {x_m: 1.8, y_m: 1.5, yaw_rad: 0.64, listen_s: 2.0}
  - stop: {x_m: 5.2, y_m: 1.2, yaw_rad: -0.09, listen_s: 2.0}
  - drive:
      waypoints_m:
      - [6.0, 1.3]
      - [7.6, 2.4]
      - [7.8, 4.6]
      speed_m_s: 0.3
  - stop: {x_m: 7.8, y_m: 5.6, yaw_rad: 1.04, listen_s: 2.0}
  - stop: {x_m: 3.0, y_m: 6.0, yaw_rad: 3.06, listen_s: 2.0}
