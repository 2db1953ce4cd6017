# yaml-language-server: $schema=../schema.json
# The Braun 2018 prototype PNSA for design sweeps: only the closed-form (analytic) model, no
# calibration, so every swept value (including the lever arms a and e) is used as given and a point
# takes about a second. Sweep it with the files beside it, e.g.
#   pnsa sweep specs/sweeps/pnsa-analytic.yaml --sweep-file specs/sweeps/pnsa-cam-arm.yml
name: pnsa-analytic
description: >
  Prototype PNSA of Braun 2018, Section IV (values from the captions of Figs. 5 and 6), analytic
  stage only, as the base design of the example sweeps in specs/sweeps/.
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
  a: 0.0286          # m, solved from C.5 with e = 0.020 m (see notes)
  e: 0.020           # m, chosen (see notes)
analytic:
  q_m_points: 191
  q_m_max: 0.95
  q_max: 0.5
  q_points: 121
  q_m_curves: [0.0, 0.2, 0.4, 0.6, 0.8]
notes:
  actuator.a: >
    Not given in the paper. Solved from C.5, k_a(0, q_m = 0) = k_I1(0) + k_II1 = -1.9 Nm/rad, with the
    closed forms (23) and (27) and the chosen e; the sweeps vary it.
  actuator.e: >
    Not given in the paper. Chosen as about a quarter of L0 (specs/paper/braun2018-pnsa.yaml
    calibrates it instead).
