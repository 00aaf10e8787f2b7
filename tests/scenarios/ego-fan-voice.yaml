name: ego-fan-voice
tier: ego-noise
description: 'A robot whose cooling fan sits 20 cm behind the pair, on its axis: its hum arrives from
  straight behind at every stop. One voice, six stops.'
seed: 601
sample_rate_hz: 48000
speed_of_sound_m_s: 343.0
room:
  size_m: [8.0, 6.0]
noise: {floor_dbfs: -75.0}
sources:
- {id: v1, kind: voice, x_m: 4.8, y_m: 2.8, level_dbfs: -36.0}
robots:
- id: r1
  mic_spacing_m: 0.2
  ego_noise: {x_m: -0.2, y_m: 0.0, fan_level_dbfs: -72.0, fan_blade_pass_hz: 240.0, motor_level_dbfs: -50.0}
  route:
  - stop: {x_m: 1.6, y_m: 1.0, yaw_rad: 0.43, listen_s: 2.0}
  - stop: {x_m: 4.0, y_m: 0.9, yaw_rad: -0.04, listen_s: 2.0}
  - stop: {x_m: 6.8, y_m: 1.2, yaw_rad: 0.11, listen_s: 2.0}
  - stop: {x_m: 6.6, y_m: 4.6, yaw_rad: 1.63, listen_s: 2.0}
  - stop: {x_m: 3.8, y_m: 5.2, yaw_rad: 2.93, listen_s: 2.0}
  - stop: {x_m: 1.4, y_m: 4.0, yaw_rad: -2.68, listen_s: 2.0}
