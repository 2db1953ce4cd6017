name: spool-moment-arm-reaches-the-anchor
robot:
  urdf: robot.urdf
  end_effector: end_effector
  springs:
  - revolute1
  effort_limit: urdf
  velocity_limit: urdf
task:
  period: 2.2041717401375274
  periodic: true
  waypoints:
  - name: p1
    t:
    - 0.0
    - 0.0
    joints:
      revolute1: 1.8541889253392017
  - name: p2
    t:
    - 0.5510429350343818
    - 1.1020858700687637
    joints:
      revolute1: 1.6541869253392016
  - name: p3
    t:
    - 2.2041717401375274
    - 2.2041717401375274
    joints:
      revolute1: 1.8541889253392017
codesign:
  time_intervals: 4
  gauss_points: 2
  spring_intervals: 2
  max_iterations: 15
  lambda_nonlinear: 0.05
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
    max_radius: 0.025
    pre_extension: 0.02
    sized: variable
    shift_margin: 0.5
description: 'shrunk by hypothesis from a generated design (generated: 1 joints (revolute),
  3 waypoints, stages codesign, spool)'
