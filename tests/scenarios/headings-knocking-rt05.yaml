name: headings-knocking-rt05
tier: similar-headings
description: 'Four poses along one wall, 3 to 5 m from knocking across a room with RT60 0.5 s: narrow
  baseline, similar headings.'
seed: 702
sample_rate_hz: 48000
speed_of_sound_m_s: 343.0
room:
  size_m: [8.0, 6.0]
  height_m: 2.6
  rt60_s: 0.5
noise: {floor_dbfs: -75.0}
sources:
- {id: k1, kind: knocking, x_m: 4.6, y_m: 4.6, level_dbfs: -33.0}
robots:
- id: r1
  mic_spacing_m: 0.2
  route:
  - stop: {x_m: 2.4, y_m: 0.9, yaw_rad: 1.4, listen_s: 2.0}
  - stop: {x_m: 3.2, y_m: 0.8, yaw_rad: 1.5, listen_s: 2.0}
  - stop: {x_m: 4.0, y_m: 0.9, yaw_rad: 1.5, listen_s: 2.0}
  - stop: {x_m: 4.8, y_m: 0.8, yaw_rad: 1.6, listen_s: 2.0}
