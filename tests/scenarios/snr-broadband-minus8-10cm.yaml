name: snr-broadband-minus8-10cm
tier: low-snr
description: A hissing broadband source under white noise at -8 dB SNR, heard by a 10 cm pair; six stops.
seed: 203
sample_rate_hz: 48000
speed_of_sound_m_s: 343.0
room:
  size_m: [7.0, 6.0]
noise: {snr_db: -8.0}
sources:
- {id: n1, kind: broadband, x_m: 3.2, y_m: 2.8, level_dbfs: -42.0}
robots:
- id: r1
  mic_spacing_m: 0.1
  route:
  - stop: {x_m: 1.2, y_m: 1.0, yaw_rad: 0.62, listen_s: 2.0}
  - stop: {x_m: 4.2, y_m: 0.9, yaw_rad: -0.03, listen_s: 2.0}
  - stop: {x_m: 5.8, y_m: 2.6, yaw_rad: 0.82, listen_s: 2.0}
  - stop: {x_m: 5.4, y_m: 5.0, yaw_rad: 1.74, listen_s: 2.0}
  - stop: {x_m: 2.6, y_m: 5.2, yaw_rad: 3.07, listen_s: 2.0}
  - stop: {x_m: 1.0, y_m: 3.6, yaw_rad: -2.36, listen_s: 2.0}
