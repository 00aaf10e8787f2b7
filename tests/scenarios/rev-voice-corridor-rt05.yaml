name: rev-voice-corridor-rt05
tier: reverberant
description: 'A hall with a partition wall (in the LADAR map only), RT60 0.5 s: a voice behind the partition''s
  end; six stops.'
seed: 302
sample_rate_hz: 48000
speed_of_sound_m_s: 343.0
room:
  size_m: [9.0, 6.0]
  height_m: 3.0
  rt60_s: 0.5
  ladar_map: true
  walls:
  - from_m: [4.5, 0.0]
    to_m: [4.5, 3.0]
noise: {floor_dbfs: -75.0}
sources:
- {id: v1, kind: voice, x_m: 5.8, y_m: 2.2, level_dbfs: -34.0}
robots:
- id: r1
  mic_spacing_m: 0.2
  route:
  - stop: {x_m: 1.4, y_m: 1.6, yaw_rad: 0.9, listen_s: 2.0}
  - stop: {x_m: 2.8, y_m: 4.2, yaw_rad: 1.08, listen_s: 2.0}
  - stop: {x_m: 4.6, y_m: 5.0, yaw_rad: 0.42, listen_s: 2.0}
  - stop: {x_m: 6.6, y_m: 4.6, yaw_rad: -0.2, listen_s: 2.0}
  - stop: {x_m: 8.0, y_m: 3.0, yaw_rad: -0.85, listen_s: 2.0}
  - stop: {x_m: 7.6, y_m: 1.0, yaw_rad: -1.77, listen_s: 2.0}
