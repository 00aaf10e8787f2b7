name: rev-knocking-hall-rt065
tier: reverberant
description: Knocking in a bare 10 x 8 m hall, RT60 0.65 s; seven stops.
seed: 303
sample_rate_hz: 48000
speed_of_sound_m_s: 343.0
room:
  size_m: [10.0, 8.0]
  height_m: 3.5
  rt60_s: 0.65
noise: {floor_dbfs: -66.0}
sources:
- {id: k1, kind: knocking, x_m: 6.2, y_m: 3.6, level_dbfs: -32.0}
robots:
- id: r1
  mic_spacing_m: 0.2
  route:
  - stop: {x_m: 2.2, y_m: 1.8, yaw_rad: 0.62, listen_s: 2.0}
  - stop: {x_m: 5.0, y_m: 1.2, yaw_rad: -0.21, listen_s: 2.0}
  - stop: {x_m: 8.4, y_m: 1.6, yaw_rad: 0.12, listen_s: 2.0}
  - stop: {x_m: 9.0, y_m: 4.8, yaw_rad: 1.39, listen_s: 2.0}
  - stop: {x_m: 7.0, y_m: 6.8, yaw_rad: 2.36, listen_s: 2.0}
  - stop: {x_m: 4.2, y_m: 6.6, yaw_rad: -3.07, listen_s: 2.0}
  - stop: {x_m: 2.6, y_m: 4.4, yaw_rad: -2.2, listen_s: 2.0}
