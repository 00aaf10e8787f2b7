name: headings-voice-four-poses
tier: similar-headings
description: 'Like the paper''s full-system run: four poses close together, all seeing the voice from
  about the same direction, 3 to 4 m away; the map smears along that direction.'
seed: 701
sample_rate_hz: 48000
speed_of_sound_m_s: 343.0
room:
  size_m: [8.0, 6.0]
noise: {floor_dbfs: -75.0}
sources:
- {id: v1, kind: voice, x_m: 5.6, y_m: 3.8, level_dbfs: -36.0}
robots:
- id: r1
  mic_spacing_m: 0.2
  route:
  - stop: {x_m: 1.8, y_m: 1.8, yaw_rad: 0.55, listen_s: 2.0}
  - stop: {x_m: 2.4, y_m: 1.4, yaw_rad: 0.6, listen_s: 2.0}
  - stop: {x_m: 2.0, y_m: 2.6, yaw_rad: 0.35, listen_s: 2.0}
  - stop: {x_m: 2.8, y_m: 1.8, yaw_rad: 0.6, listen_s: 2.0}
