name: spool-cable-tangent-cusp
robot:
  urdf: robot.urdf
  end_effector: end_effector
  springs:
  - prismatic1
  effort_limit: urdf
  velocity_limit: urdf
  transmission:
    prismatic1: 0.1
task:
  period: 2.9082354482916704
  periodic: true
  waypoints:
  - name: p1
    t:
    - 0.0
    - 0.48470590804861174
    joints:
      prismatic1: -0.17143572480723607
  - name: p2
    t:
    - 0.9694118160972235
    - 0.9694118160972235
    joints:
      prismatic1: -0.07143572480723606
  - name: p3
    t:
    - 1.4541177241458352
    - 1.4541177241458352
    joints:
      prismatic1: -0.17143572480723607
  - name: p4
    t:
    - 2.9082354482916704
    - 2.9082354482916704
    joints:
      prismatic1: -0.17143572480723607
codesign:
  time_intervals: 6
  gauss_points: 2
  spring_intervals: 2
  max_iterations: 15
  lambda_nonlinear: 0.5
  spring_range: joint_limits
  lambda_sweep: []
  sweep_joint: 1
  stiffness_constraint:
    joint: 1
    k_min: 0.0
    at_waypoints:
    - p1
    co_optimise: true
spool:
  design: nonlinear
  trajectory: optimal
  range: spring
  points: 31
  outline_points: 91
  check_points: 31
  joints:
  - reduction_ratio: 3.0
    anchor_distance: 0.17362047560444943
    max_radius: 0.10345287831673505
    pre_extension: 0.05532324659029535
    sized: variable
    shift_margin: 0.6870127731526687
description: 'shrunk by hypothesis from a generated design (generated: 1 joints (prismatic),
  4 waypoints, stages codesign, spool)'
