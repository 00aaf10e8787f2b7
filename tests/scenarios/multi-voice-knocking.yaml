name: multi-voice-knocking
tier: multi-source
description: Two victims 3 m apart, one calling and one knocking, free field; seven stops.
seed: 401
sample_rate_hz: 48000
speed_of_sound_m_s: 343.0
room:
  size_m: [9.0, 7.0]
noise: {floor_dbfs: -75.0}
sources:
- {id: v1, kind: voice, x_m: 3.0, y_m: 4.6, level_dbfs: -35.0}
- {id: k1, kind: knocking, x_m: 6.0, y_m: 3.8, level_dbfs: -33.0}
robots:
- id: r1
  mic_spacing_m: 0.2
  route:
  - stop: {x_m: 1.4, y_m: 2.2, yaw_rad: 1.08, listen_s: 2.0}
  - stop: {x_m: 3.6, y_m: 1.6, yaw_rad: -0.27, listen_s: 2.0}
  - stop: {x_m: 6.4, y_m: 1.2, yaw_rad: -0.14, listen_s: 2.0}
  - stop: {x_m: 8.0, y_m: 3.2, yaw_rad: 0.9, listen_s: 2.0}
  - stop: {x_m: 7.4, y_m: 6.0, yaw_rad: 1.78, listen_s: 2.0}
  - stop: {x_m: 4.6, y_m: 6.2, yaw_rad: 3.07, listen_s: 2.0}
  - stop: {x_m: 1.6, y_m: 5.8, yaw_rad: -3.01, listen_s: 2.0}
