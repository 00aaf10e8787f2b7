name: snr-knocking-minus8
tier: low-snr
description: Knocking under white noise at -8 dB SNR; five stops.
seed: 202
sample_rate_hz: 48000
speed_of_sound_m_s: 343.0
room:
  size_m: [8.0, 6.0]
noise: {snr_db: -8.0}
sources:
- {id: k1, kind: knocking, x_m: 5.0, y_m: 2.4, level_dbfs: -34.0}
robots:
- id: r1
  mic_spacing_m: 0.2
  route:
  - stop: {x_m: 1.6, y_m: 3.8, yaw_rad: 0.63, listen_s: 2.0}
  - stop: {x_m: 3.2, y_m: 5.2, yaw_rad: 0.72, listen_s: 2.0}
  - stop: {x_m: 6.2, y_m: 4.8, yaw_rad: -0.13, listen_s: 2.0}
  - stop: {x_m: 7.2, y_m: 2.0, yaw_rad: -1.23, listen_s: 2.0}
  - stop: {x_m: 3.4, y_m: 1.0, yaw_rad: -2.88, listen_s: 2.0}
