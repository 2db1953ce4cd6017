# yaml-language-server: $schema=../../../specs/schema.json
# Test fixture (tests/robustness): specs/paper/braun2018-pnsa.yaml without calibration and dynamics, with
# a small exact-mechanism grid, so a run lasts several seconds and can be killed part-way through.
name: robust-mech
description: >
  Prototype PNSA of Braun 2018, Section IV: variable-length leaf spring with extension springs
  (positive, tunable stiffness) in parallel with an eccentric cam and compression spring (passive
  negative stiffness). Values from the captions of Figs. 5 and 6; the lever arms a = OA and e = AB
  are not given in the paper (see notes).
actuator:
  leaf:
    L0: 0.077        # m, Fig. 5(b): effective length of the plates
    E: 200.0e+9      # Pa, Fig. 5(b): spring steel
    I: 11.6e-12      # m^4, Fig. 5(b): total area moment of inertia of the stack
  extension_spring:
    k_e: 1360.0      # N/m, Fig. 5(b)
    F_e0: 70.0       # N, Fig. 5(b): "pre-extended by F_e0 ~ 70 N"
  cam:
    R: 0.016         # m, Fig. 6 caption
    r: 0.006         # m, Fig. 6 caption
    k_c: 21900.0     # N/m, Fig. 6 caption
  a: 0.030           # m, starting value of the calibration (see notes)
  e: 0.020           # m, starting value of the calibration (see notes)
analytic:
  q_m_points: 191
  q_m_max: 0.95
  q_max: 0.5
  q_points: 121
  q_m_curves: [0.0, 0.2, 0.4, 0.6, 0.8]
mechanism:
  q_max: 1.0
  q_points: 21
  q_m_max: 0.9
  q_m_points: 3
  sweep_points: 5
  stiffness_points: 5
  unilateral: true
  imperfection_torque: 0.0
