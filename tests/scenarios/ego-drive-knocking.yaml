name: ego-drive-knocking
tier: ego-noise
description: 'Listening while driving: motors and tracks loud, the fan off-axis behind and to the right.
  Knocking, two listening drives and four stops, RT60 0.35 s.'
seed: 602
sample_rate_hz: 48000
speed_of_sound_m_s: 343.0
room:
  size_m: [9.0, 6.0]
  height_m: 2.6
  rt60_s: 0.35
noise: {floor_dbfs: -75.0}
sources:
- {id: k1, kind: knocking, x_m: 5.4, y_m: 3.4, level_dbfs: -32.0}
robots:
- id: r1
  mic_spacing_m: 0.2
  ego_noise: {x_m: -0.18, y_m: -0.08, fan_level_dbfs: -70.0, fan_blade_pass_hz: 310.0, motor_level_dbfs: -48.0}
  route:
  - stop: {x_m: 1.6, y_m: 1.4, yaw_rad: 0.69, listen_s: 2.0}
  - drive:
      waypoints_m:
      - [2.0, 1.2]
      - [4.4, 1.0]
      speed_m_s: 0.3
  - stop: {x_m: 6.0, y_m: 0.9, yaw_rad: -0.11, listen_s: 2.0}
  - drive:
      waypoints_m:
      - [6.8, 1.4]
      - [7.8, 3.0]
      speed_m_s: 0.25
  - stop: {x_m: 8.0, y_m: 4.8, yaw_rad: 1.1, listen_s: 2.0}
  - stop: {x_m: 3.0, y_m: 5.2, yaw_rad: 3.06, listen_s: 2.0}
