name: ff-voice-centre
tier: free-field
description: One person calling from the middle of an open 8 x 6 m arena; one robot makes a loop of six
  stops round them, stopping where it happens to face.
seed: 101
sample_rate_hz: 48000
speed_of_sound_m_s: 343.0
room:
  size_m: [8.0, 6.0]
noise: {floor_dbfs: -75.0}
sources:
- {id: v1, kind: voice, x_m: 4.6, y_m: 3.2, level_dbfs: -36.0}
robots:
- id: r1
  mic_spacing_m: 0.2
  route:
  - stop: {x_m: 1.5, y_m: 1.2, yaw_rad: 0.61, listen_s: 2.0}
  - stop: {x_m: 3.8, y_m: 0.9, yaw_rad: -0.13, listen_s: 2.0}
  - stop: {x_m: 6.6, y_m: 1.4, yaw_rad: 0.18, listen_s: 2.0}
  - stop: {x_m: 6.9, y_m: 4.6, yaw_rad: 1.48, listen_s: 2.0}
  - stop: {x_m: 4.2, y_m: 5.2, yaw_rad: 2.92, listen_s: 2.0}
  - stop: {x_m: 1.6, y_m: 4.4, yaw_rad: -2.84, listen_s: 2.0}
