name: rate-voice-office-16k
tier: sample-rate
description: 'A voice in a furnished 7 x 5 m office, RT60 0.35 s, recorded at 16 kHz (a robot''s
  speech-grade recorder); five stops.'
seed: 801
sample_rate_hz: 16000
speed_of_sound_m_s: 343.0
room:
  size_m: [7.0, 5.0]
  height_m: 2.7
  rt60_s: 0.35
noise: {floor_dbfs: -72.0}
sources:
- {id: v1, kind: voice, x_m: 4.7, y_m: 3.1, level_dbfs: -34.0}
robots:
- id: r1
  mic_spacing_m: 0.2
  route:
  - stop: {x_m: 1.3, y_m: 1.1, yaw_rad: 0.42, listen_s: 2.0}
  - stop: {x_m: 3.6, y_m: 0.8, yaw_rad: 0.05, listen_s: 2.0}
  - stop: {x_m: 6.2, y_m: 1.3, yaw_rad: 1.9, listen_s: 2.0}
  - stop: {x_m: 5.9, y_m: 4.3, yaw_rad: -2.5, listen_s: 2.0}
  - stop: {x_m: 2.2, y_m: 4.0, yaw_rad: -0.7, listen_s: 2.0}
