# Test fixture: tests/specs/small.yaml with exactly five mistakes (tests/test_spec.py).
name: five-mistakes
actuator:
  leaf:
    L0: 0.077
    E: 200.0e+9
    I: .nan            # mistake 1: not finite
  extension_spring:
    k_e: 1360.0
    k_ee: 10.0         # mistake 2: unknown key, close to k_e
    F_e0: 70.0
  cam:
    R: 0.016
    r: 0.006
    k_c: -5            # mistake 3: out of range (must be > 0 N/m)
  # mistake 4: a (lever arm OA) is missing
  e: 0.020
analytic:
  q_m_points: 41
  q_points: many       # mistake 5: wrong type
