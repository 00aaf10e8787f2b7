name: rate-voice-knocking-44k
tier: sample-rate
description: 'A voice and knocking at once in a 9 x 7 m storeroom, RT60 0.4 s, recorded at 44.1 kHz;
  six stops.'
seed: 802
sample_rate_hz: 44100
speed_of_sound_m_s: 343.0
room:
  size_m: [9.0, 7.0]
  height_m: 3.0
  rt60_s: 0.4
noise: {floor_dbfs: -70.0}
sources:
- {id: v1, kind: voice, x_m: 2.6, y_m: 4.9, level_dbfs: -34.0}
- {id: k1, kind: knocking, x_m: 6.5, y_m: 2.3, level_dbfs: -32.0}
robots:
- id: r1
  mic_spacing_m: 0.2
  route:
  - stop: {x_m: 1.2, y_m: 1.3, yaw_rad: 0.8, listen_s: 2.0}
  - stop: {x_m: 4.4, y_m: 1.0, yaw_rad: -0.3, listen_s: 2.0}
  - stop: {x_m: 7.9, y_m: 1.1, yaw_rad: 1.2, listen_s: 2.0}
  - stop: {x_m: 7.8, y_m: 5.6, yaw_rad: 2.7, listen_s: 2.0}
  - stop: {x_m: 4.8, y_m: 6.0, yaw_rad: -2.9, listen_s: 2.0}
  - stop: {x_m: 1.4, y_m: 5.9, yaw_rad: -1.4, listen_s: 2.0}
