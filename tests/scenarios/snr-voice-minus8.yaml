name: snr-voice-minus8
tier: low-snr
description: 'The paper''s test pattern: white sensor noise at -8 dB SNR (full band, per recording) against
  one calling voice; six stops.'
seed: 201
sample_rate_hz: 48000
speed_of_sound_m_s: 343.0
room:
  size_m: [8.0, 6.0]
noise: {snr_db: -8.0}
sources:
- {id: v1, kind: voice, x_m: 3.4, y_m: 3.6, level_dbfs: -36.0}
robots:
- id: r1
  mic_spacing_m: 0.2
  route:
  - stop: {x_m: 1.4, y_m: 1.3, yaw_rad: 0.73, listen_s: 2.0}
  - stop: {x_m: 4.0, y_m: 1.0, yaw_rad: -0.11, listen_s: 2.0}
  - stop: {x_m: 6.2, y_m: 2.2, yaw_rad: 0.5, listen_s: 2.0}
  - stop: {x_m: 6.4, y_m: 4.6, yaw_rad: 1.49, listen_s: 2.0}
  - stop: {x_m: 3.6, y_m: 5.4, yaw_rad: 2.86, listen_s: 2.0}
  - stop: {x_m: 1.2, y_m: 4.8, yaw_rad: -2.9, listen_s: 2.0}
