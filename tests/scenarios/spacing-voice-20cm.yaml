name: spacing-voice-20cm
tier: spacing
description: 'The same room, voice and stops heard by a 20 cm pair (RT60 0.4 s): its twin differs only
  in the spacing.'
seed: 502
sample_rate_hz: 48000
speed_of_sound_m_s: 343.0
room:
  size_m: [8.0, 6.5]
  height_m: 2.7
  rt60_s: 0.4
noise: {floor_dbfs: -75.0}
sources:
- {id: v1, kind: voice, x_m: 4.4, y_m: 3.4, level_dbfs: -36.0}
robots:
- id: r1
  mic_spacing_m: 0.2
  route:
  - stop: {x_m: 1.2, y_m: 1.4, yaw_rad: 0.91, listen_s: 2.0}
  - stop: {x_m: 3.8, y_m: 1.0, yaw_rad: -0.15, listen_s: 2.0}
  - stop: {x_m: 6.6, y_m: 1.8, yaw_rad: 0.28, listen_s: 2.0}
  - stop: {x_m: 6.8, y_m: 4.8, yaw_rad: 1.5, listen_s: 2.0}
  - stop: {x_m: 3.6, y_m: 5.6, yaw_rad: 2.9, listen_s: 2.0}
  - stop: {x_m: 1.2, y_m: 4.2, yaw_rad: -2.61, listen_s: 2.0}
