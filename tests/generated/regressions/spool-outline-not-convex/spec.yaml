name: spool-outline-not-convex
robot:
  urdf: robot.urdf
  end_effector: end_effector
  springs:
  - continuous1
  effort_limit: urdf
  velocity_limit: urdf
task:
  period: 0.5
  periodic: true
  waypoints:
  - name: p1
    t:
    - 0.0
    - 0.125
    joints:
      continuous1: 0.0
      continuous2: 0.0
      revolute3: 0.1
  - name: p2
    t:
    - 0.25
    - 0.25
    joints:
      continuous1: -1.5707963267948966
      continuous2: -1.5707963267948966
      revolute3: 0.30000000000000004
  - name: p3
    t:
    - 0.5
    - 0.5
    joints:
      continuous1: 0.0
      continuous2: 0.0
      revolute3: 0.1
codesign:
  time_intervals: 4
  gauss_points: 2
  spring_intervals: 2
  max_iterations: 15
  lambda_nonlinear: 0.01
  spring_range:
  - - -1.6707963267948966
    - 0.1
  - - -1.6707963267948966
    - 0.1
  - - 0.0
    - 1.0
  lambda_sweep: []
  sweep_joint: 1
spool:
  design: nonlinear
  trajectory: optimal
  range: trajectory
  points: 31
  outline_points: 91
  check_points: 31
  joints:
  - reduction_ratio: 0.5
    anchor_distance: 0.05
    max_radius: 0.010000000000000002
    pre_extension: 0.02
    sized: variable
    shift_margin: 0.5
description: 'shrunk by hypothesis from a generated design (generated: 3 joints (continuous,
  continuous, revolute), 3 waypoints, stages codesign, spool)'
