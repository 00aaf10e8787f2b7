name: ego-empty-arena
tier: ego-noise
description: 'No victim at all: only the robot''s own fan and the hall''s noise. Whatever is found is
  a false alarm.'
seed: 603
sample_rate_hz: 48000
speed_of_sound_m_s: 343.0
room:
  size_m: [8.0, 6.0]
  ladar_map: true
noise: {floor_dbfs: -66.0}
sources: []
robots:
- id: r1
  mic_spacing_m: 0.2
  ego_noise: {x_m: -0.2, y_m: 0.0, fan_level_dbfs: -72.0, fan_blade_pass_hz: 240.0, motor_level_dbfs: -50.0}
  route:
  - stop: {x_m: 1.5, y_m: 1.2, yaw_rad: 0.61, listen_s: 2.0}
  - stop: {x_m: 4.0, y_m: 1.0, yaw_rad: -0.08, listen_s: 2.0}
  - stop: {x_m: 6.6, y_m: 1.6, yaw_rad: 0.23, listen_s: 2.0}
  - stop: {x_m: 6.6, y_m: 4.6, yaw_rad: 1.57, listen_s: 2.0}
  - stop: {x_m: 4.0, y_m: 5.0, yaw_rad: 2.99, listen_s: 2.0}
  - stop: {x_m: 1.4, y_m: 4.4, yaw_rad: -2.91, listen_s: 2.0}
