# yaml-language-server: $schema=../../../specs/schema.json
# Test fixture (tests/robustness): every stage of specs/paper/braun2018-pnsa.yaml except the slow calibration,
# at reduced resolution (small analytic and mechanism grids, 101 dynamics samples). a and e are the exact-model
# calibration (docs/paper-notes/mechanism.md, 13): with the uncalibrated 30 mm / 20 mm the PNSA step leaves the
# torque map. Used for the table scan, determinism and the kill tests.
name: robust-all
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
  a: 0.088           # m, the exact-model calibration of docs/paper-notes/mechanism.md item 13
  e: 0.436           # m, idem
analytic:
  q_m_points: 41
  q_m_max: 0.95
  q_max: 0.5
  q_points: 31
  q_m_curves: [0.0, 0.5]
mechanism:
  q_max: 1.0
  q_points: 11
  q_m_max: 0.9
  q_m_points: 4
  sweep_points: 3
  stiffness_points: 3
  unilateral: true
  imperfection_torque: 0.0
  datasheet_settings: [0.0, 0.9]
dynamics:
  efficiency: 0.81
  samples: 101
