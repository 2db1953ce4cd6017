name: bad
analytic:
  q_m_points: 191
  q_m_max: 0.95
  q_max: 0.5
  q_points: 121
  q_m_curves:
  - 0.0
  - 0.2
  - 0.4
  - 0.6
  - 0.8
