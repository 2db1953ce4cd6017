name: emulation-auto-offset-outside-the-spring
stages:
- emulation
actuator:
  leaf:
    L0: 0.077
    E: 200000000000.0
    I: 1.16e-11
  extension_spring:
    k_e: 1360.0
    F_e0: 70.0
  cam:
    R: 0.016
    r: 0.006
    k_c: 21900.0
  a: 0.0873
  e: 0.425
mechanism:
  q_m_max: 0.9
task:
  period: 1.0
  periodic: true
  waypoints:
  - name: p1
    t:
    - 0.0
    - 0.0
    joints:
    - -0.3
  - name: p2
    t:
    - 0.5
    - 0.5
    joints:
    - 0.4
  - name: p3
    t:
    - 1.0
    - 1.0
    joints:
    - -0.3
codesign:
  time_intervals: 4
  gauss_points: 2
  spring_intervals: 2
  max_iterations: 15
  lambda_sweep: []
emulation:
  joint: revolute1
  transmission:
    ratio: 1.0
    joint_offset: auto
    preload: 1000.0
  map_q_points: 21
  map_q_m_points: 4
  schedule_points: 9
  program_intervals: 4
robot:
  urdf: robot.urdf
  end_effector: end_effector
