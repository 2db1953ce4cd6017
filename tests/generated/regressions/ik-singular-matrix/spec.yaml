name: ik-singular-matrix
robot:
  urdf: robot.urdf
  end_effector: end_effector
  springs: all
  velocity_limit: none
task:
  period: 1.0
  periodic: true
  waypoints:
  - name: p1
    t:
    - 0.0
    - 0.0
    joints:
    - 1.5
    - -0.5601002520529921
    - 0.0
    - 1.0e-10
    - 1.0e-05
    - 0.0
    - 0.0
  - name: p2
    t:
    - 0.5
    - 0.5
    position:
    - -0.7532375947509894
    - -0.5254675928535992
    - 0.36946532806797916
  - name: p3
    t:
    - 1.0
    - 1.0
    joints:
    - 1.5
    - -0.5601002520529921
    - 0.0
    - 1.0e-10
    - 1.0e-05
    - 0.0
    - 0.0
codesign:
  time_intervals: 4
  gauss_points: 2
  spring_intervals: 2
  max_iterations: 15
  lambda_sweep: []
  sweep_joint: 1
description: a generated 7-joint arm (hypothesis) and one reachable position target, the forward kinematics of a configuration within its limits
  revolute, revolute, revolute, prismatic, revolute, prismatic), 4 waypoints, stages
  codesign, emulation)'
