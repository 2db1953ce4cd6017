name: spool-cable-cuts-the-outline
robot:
  urdf: robot.urdf
  end_effector: end_effector
  springs:
  - continuous3
  effort_limit: urdf
  velocity_limit: urdf
task:
  period: 2.694374069872098
  periodic: true
  waypoints:
  - name: p1
    t:
    - 0.0
    - 0.0
    joints:
    - 0.2203906802028569
    - 0.0
    - 0.0
  - name: p2
    t:
    - 0.6735935174680245
    - 0.6735935174680245
    joints:
    - 0.3203906802028569
    - 0.5979953696367323
    - 2.8274333882308134
  - name: p3
    t:
    - 1.347187034936049
    - 1.347187034936049
    joints:
      revolute1: 0.2203906802028569
      revolute2: 0.0
      continuous3: -1.9693724666010708
  - name: p4
    t:
    - 2.694374069872098
    - 2.694374069872098
    joints:
    - 0.2203906802028569
    - 0.0
    - 0.0
codesign:
  time_intervals: 4
  gauss_points: 2
  spring_intervals: 2
  max_iterations: 15
  lambda_nonlinear: 0.99999
  spring_range:
  - - 0.17039068020285691
    - 0.670390680202857
  - - -0.49139185438111577
    - 2.4985849938025453
  - - -2.4853596755371323
    - 3.343420597166875
  lambda_sweep: []
  sweep_joint: 3
spool:
  design: nonlinear
  trajectory: optimal
  range: spring
  points: 31
  outline_points: 91
  check_points: 31
  joints:
  - reduction_ratio: 0.9744590043079928
    anchor_distance: 0.05
    max_radius: 0.0387100129190067
    pre_extension: 0.26672460154690836
    sized: variable
    shift_margin: 0.5
description: 'shrunk by hypothesis from a generated design (generated: 3 joints (revolute,
  revolute, continuous), 4 waypoints, stages codesign, spool)'
