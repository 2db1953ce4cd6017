name: spool-beyond-the-anchor-clearance
robot:
  urdf: robot.urdf
  end_effector: end_effector
  springs:
  - revolute1
  effort_limit: urdf
  velocity_limit: urdf
task:
  period: 1.34531001051832
  periodic: true
  waypoints:
  - name: p1
    t:
    - 0.0
    - 0.0
    joints:
      revolute1: 0.05
  - name: p2
    t:
    - 0.33632750262958
    - 0.33632750262958
    joints:
      revolute1: 0.15000000000000002
  - name: p3
    t:
    - 1.00898250788874
    - 1.34531001051832
    joints:
      revolute1: 0.05
codesign:
  time_intervals: 4
  gauss_points: 2
  spring_intervals: 2
  max_iterations: 15
  lambda_nonlinear: 0.01
  spring_range: joint_limits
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
description: 'shrunk by hypothesis from a generated design (generated: 1 joints (revolute),
  3 waypoints, stages codesign, spool)'
