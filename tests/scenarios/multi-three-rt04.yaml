name: multi-three-rt04
tier: multi-source
description: A voice, a whistle and a beeper at once in a room with RT60 0.4 s; eight stops.
seed: 402
sample_rate_hz: 48000
speed_of_sound_m_s: 343.0
room:
  size_m: [9.0, 7.0]
  height_m: 2.8
  rt60_s: 0.4
noise: {floor_dbfs: -75.0}
sources:
- {id: v1, kind: voice, x_m: 2.6, y_m: 2.4, level_dbfs: -34.0}
- {id: w1, kind: whistle, x_m: 6.2, y_m: 2.0, level_dbfs: -32.0}
- {id: b1, kind: beeper, x_m: 4.6, y_m: 5.2, level_dbfs: -34.0}
robots:
- id: r1
  mic_spacing_m: 0.2
  route:
  - stop: {x_m: 1.4, y_m: 1.0, yaw_rad: 0.51, listen_s: 2.0}
  - stop: {x_m: 4.4, y_m: 0.8, yaw_rad: -0.07, listen_s: 2.0}
  - stop: {x_m: 7.8, y_m: 1.2, yaw_rad: 0.12, listen_s: 2.0}
  - stop: {x_m: 7.8, y_m: 4.4, yaw_rad: 1.57, listen_s: 2.0}
  - stop: {x_m: 6.6, y_m: 6.2, yaw_rad: 2.16, listen_s: 2.0}
  - stop: {x_m: 2.8, y_m: 6.2, yaw_rad: -3.14, listen_s: 2.0}
  - stop: {x_m: 1.2, y_m: 4.2, yaw_rad: -2.25, listen_s: 2.0}
  - stop: {x_m: 4.4, y_m: 3.4, yaw_rad: -0.24, listen_s: 2.0}
