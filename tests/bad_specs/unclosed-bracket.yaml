name: a
analytic:
  q_m_curves: [0.0, 0.5
