name: rev-whistle-basement-rt08
tier: reverberant
description: 'A tiled basement room, RT60 0.8 s: a whistle; five stops.'
seed: 304
sample_rate_hz: 48000
speed_of_sound_m_s: 343.0
room:
  size_m: [7.0, 5.0]
  height_m: 2.4
  rt60_s: 0.8
noise: {floor_dbfs: -75.0}
sources:
- {id: w1, kind: whistle, x_m: 2.4, y_m: 3.4, level_dbfs: -30.0}
robots:
- id: r1
  mic_spacing_m: 0.2
  route:
  - stop: {x_m: 5.6, y_m: 1.2, yaw_rad: 2.48, listen_s: 2.0}
  - stop: {x_m: 3.4, y_m: 1.0, yaw_rad: -3.05, listen_s: 2.0}
  - stop: {x_m: 1.2, y_m: 1.4, yaw_rad: 2.96, listen_s: 2.0}
  - stop: {x_m: 4.6, y_m: 3.8, yaw_rad: 0.61, listen_s: 2.0}
  - stop: {x_m: 5.8, y_m: 2.8, yaw_rad: -0.69, listen_s: 2.0}
