# yaml-language-server: $schema=../../specs/schema.json
# Test fixture: specs/paper/braun2018-pnsa.yaml at reduced resolution for tests/pipeline/test_stage_braun.py.
# Same physics (actuator, calibration targets and bounds, slider motions, loads); only grids are smaller.
name: braun-small
description: >
  Prototype PNSA of Braun 2018 (Section IV) at reduced resolution: calibration of a = OA and e = AB with
  the exact model, the exact mechanism family, and the dynamics stage's step responses and knee tasks.
actuator:
  leaf:
    L0: 0.077        # m, Fig. 5(b)
    E: 200.0e+9      # Pa, Fig. 5(b)
    I: 11.6e-12      # m^4, Fig. 5(b)
  extension_spring:
    k_e: 1360.0      # N/m, Fig. 5(b)
    F_e0: 70.0       # N, Fig. 5(b)
  cam:
    R: 0.016         # m, Fig. 6 caption
    r: 0.006         # m, Fig. 6 caption
    k_c: 21900.0     # N/m, Fig. 6 caption
  a: 0.030           # m, starting value of the calibration
  e: 0.020           # m, starting value of the calibration
calibration:
  model: exact
  unknowns:
    - {name: a, lower: 0.005, upper: 0.20, initial: 0.030}
    - {name: e, lower: 0.000, upper: 0.60, initial: 0.020}
  targets:
    - {name: k_a_origin_qm_zero, wanted: -1.9, weight: 1.0, source: "C.5"}
    - {name: q_m0, wanted: 0.6, weight: 1.0, source: "Sec. V-B"}
    - {name: stiffness_log_slope, wanted: -3.0, weight: 0.5, source: "Sec. V-A"}
analytic:
  q_m_points: 41
  q_m_max: 0.95
  q_max: 0.5
  q_points: 31
  q_m_curves: [0.0, 0.4, 0.8]
mechanism:
  q_max: 1.0
  q_points: 61
  q_m_max: 0.9
  q_m_points: 7
  stiffness_points: 19
  sweep_points: 19
  unilateral: true
  imperfection_torque: 0.0
dynamics:
  efficiency: 0.81   # C.8: 90 % motor x 90 % ball screw
  samples: 301
  sea_grid: {alpha: [2.0, 20.0], beta: [0.5, 10.0], k_0: [1.0, 100.0]}
  stance:
    mass: 0.3
    com_distance: 0.1
    extra_moment: 0.05
    damping: 0.5
    slider: {levels: [0.58, 0.78, 0.58], holds: [1.0, 2.0, 2.0], ramps: [2.0, 2.0]}
  swing:
    mass: 0.3
    com_distance: 0.15
    thigh_angle: 0.3
    damping: 0.1
    slider: {levels: [0.78, 0.0, 0.9], holds: [0.3, 0.4, 0.5], ramps: [0.6, 0.8]}
