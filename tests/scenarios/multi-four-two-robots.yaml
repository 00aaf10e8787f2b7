name: multi-four-two-robots
tier: multi-source
description: Four sources in a 10 x 8 m arena (voice, knocking, whistle, broadband), searched by two robots
  from opposite corners, five stops each.
seed: 403
sample_rate_hz: 48000
speed_of_sound_m_s: 343.0
room:
  size_m: [10.0, 8.0]
  ladar_map: true
noise: {floor_dbfs: -66.0}
sources:
- {id: v1, kind: voice, x_m: 2.8, y_m: 2.6, level_dbfs: -34.0}
- {id: k1, kind: knocking, x_m: 7.2, y_m: 2.2, level_dbfs: -32.0}
- {id: w1, kind: whistle, x_m: 6.8, y_m: 5.8, level_dbfs: -30.0}
- {id: n1, kind: broadband, x_m: 3.0, y_m: 5.6, level_dbfs: -40.0}
robots:
- id: r1
  mic_spacing_m: 0.2
  route:
  - stop: {x_m: 1.6, y_m: 1.2, yaw_rad: 0.57, listen_s: 2.0}
  - stop: {x_m: 4.8, y_m: 1.0, yaw_rad: -0.06, listen_s: 2.0}
  - stop: {x_m: 5.0, y_m: 3.8, yaw_rad: 1.5, listen_s: 2.0}
  - stop: {x_m: 2.2, y_m: 4.2, yaw_rad: 3.0, listen_s: 2.0}
  - stop: {x_m: 1.2, y_m: 6.8, yaw_rad: 1.94, listen_s: 2.0}
- id: r2
  mic_spacing_m: 0.2
  route:
  - stop: {x_m: 8.6, y_m: 6.8, yaw_rad: -2.48, listen_s: 2.0}
  - stop: {x_m: 5.0, y_m: 7.0, yaw_rad: 3.09, listen_s: 2.0}
  - stop: {x_m: 4.8, y_m: 4.6, yaw_rad: -1.65, listen_s: 2.0}
  - stop: {x_m: 8.6, y_m: 4.0, yaw_rad: -0.16, listen_s: 2.0}
  - stop: {x_m: 8.8, y_m: 1.0, yaw_rad: -1.5, listen_s: 2.0}
