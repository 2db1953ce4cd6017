# yaml-language-server: $schema=../../specs/schema.json
# Test fixture: the paper spec (specs/paper/braun2018-pnsa.yaml) at reduced resolution, so runs take ~1 s.
# The prototype positive-negative stiffness actuator of Braun, Chalvet & Dahiya 2018 (IEEE T-RO).
name: small-pnsa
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
  a: 0.0286          # m, derived from C.5 (see notes)
  e: 0.020           # m, chosen (see notes)
analytic:
  q_m_points: 41
  q_m_max: 0.95
  q_max: 0.5
  q_points: 31
  q_m_curves: [0.0, 0.5]
notes:
  actuator.e: >
    Not given in the paper. Chosen as about a quarter of L0, a connector compact enough for the
    prototype's photograph (Fig. 4(a)); the mechanism stage calibrates it against the paper's reported
    figures.
  actuator.a: >
    Not given in the paper. Solved from C.5, k_a(0, q_m = 0) = k_I1(0) + k_II1 = -1.9 Nm/rad, with the
    closed forms (23) and (27) and the chosen e.
