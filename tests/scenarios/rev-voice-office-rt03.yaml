name: rev-voice-office-rt03
tier: reverberant
description: 'A furnished office, RT60 0.3 s: one voice, five stops.'
seed: 301
sample_rate_hz: 48000
speed_of_sound_m_s: 343.0
room:
  size_m: [6.0, 5.0]
  height_m: 2.6
  rt60_s: 0.3
noise: {floor_dbfs: -75.0}
sources:
- {id: v1, kind: voice, x_m: 4.2, y_m: 3.4, level_dbfs: -36.0}
robots:
- id: r1
  mic_spacing_m: 0.2
  route:
  - stop: {x_m: 1.2, y_m: 1.2, yaw_rad: 0.79, listen_s: 2.0}
  - stop: {x_m: 3.4, y_m: 0.9, yaw_rad: -0.14, listen_s: 2.0}
  - stop: {x_m: 5.3, y_m: 1.6, yaw_rad: 0.35, listen_s: 2.0}
  - stop: {x_m: 2.6, y_m: 4.3, yaw_rad: 2.36, listen_s: 2.0}
  - stop: {x_m: 1.0, y_m: 3.2, yaw_rad: -2.54, listen_s: 2.0}
