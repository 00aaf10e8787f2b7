name: ff-beeper-large-arena
tier: free-field
description: 'A rescue beacon beeping at 3.2 kHz in a 10 x 8 m arena, seven stops round it. A pure tone
  repeats its correlation every period: a hard case for a pair.'
seed: 103
sample_rate_hz: 48000
speed_of_sound_m_s: 343.0
room:
  size_m: [10.0, 8.0]
noise: {floor_dbfs: -75.0}
sources:
- {id: b1, kind: beeper, x_m: 5.8, y_m: 4.6, level_dbfs: -32.0}
robots:
- id: r1
  mic_spacing_m: 0.2
  route:
  - stop: {x_m: 2.0, y_m: 2.0, yaw_rad: 0.79, listen_s: 2.0}
  - stop: {x_m: 4.5, y_m: 1.5, yaw_rad: -0.2, listen_s: 2.0}
  - stop: {x_m: 7.8, y_m: 2.0, yaw_rad: 0.15, listen_s: 2.0}
  - stop: {x_m: 9.0, y_m: 4.5, yaw_rad: 1.12, listen_s: 2.0}
  - stop: {x_m: 8.0, y_m: 7.0, yaw_rad: 1.95, listen_s: 2.0}
  - stop: {x_m: 5.0, y_m: 7.2, yaw_rad: 3.08, listen_s: 2.0}
  - stop: {x_m: 2.2, y_m: 5.5, yaw_rad: -2.6, listen_s: 2.0}
