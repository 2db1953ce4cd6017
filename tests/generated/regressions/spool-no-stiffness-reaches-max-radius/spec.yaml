name: spool-no-stiffness-reaches-max-radius
robot:
  urdf: robot.urdf
  end_effector: end_effector
  springs:
  - continuous3
  effort_limit: urdf
task:
  period: 2.00001
  periodic: true
  waypoints:
  - name: p1
    t:
    - 0.0
    - 0.5000025
    joints:
      continuous3: 0.9131930980021634
      continuous4: -1.1451529139419516
      continuous2: 0.3333333333333333
      continuous1: -2.461691463912335
  - name: p2
    t:
    - 0.7500037500000001
    - 1.25000625
    joints:
      continuous1: -0.34893038224851936
      continuous4: 0.07155429827795166
      continuous3: 0.16540892890859743
      continuous2: 1.4274112858357766
  - name: p3
    t:
    - 1.5000075000000002
    - 1.5000075000000002
    joints:
      continuous2: 2.379235366322361
      continuous1: -0.9820626154602478
      continuous4: -0.0002497439005113559
      continuous3: 1.192694601295544
  - name: p4
    t:
    - 2.00001
    - 2.00001
    joints:
      continuous3: 0.9131930980021634
      continuous4: -1.1451529139419516
      continuous2: 0.3333333333333333
      continuous1: -2.461691463912335
    stop: false
codesign:
  time_intervals: 8
  gauss_points: 3
  spring_intervals: 2
  max_iterations: 18
  lambda_nonlinear: 1.9804948331104852
  spring_range:
  - - -2.7094780894347488
    - -0.10114375672610551
  - - -0.44428853207403146
    - 3.1568572317297257
  - - -0.23441062619713932
    - 1.5925141564012808
  - - -1.4677774500276646
    - 0.3941788343636646
  lambda_sweep: []
  sweep_joint: 3
spool:
  design: nonlinear
  trajectory: initial
  range: spring
  points: 50
  outline_points: 116
  check_points: 57
  joints:
  - reduction_ratio: 1.6287151314554575
    anchor_distance: 0.2556269690353744
    max_radius: 0.20450157522829954
    pre_extension: 0.15598298247438083
    sized: variable
    shift_margin: 0.647
description: a generated 4-joint chain of continuous joints (hypothesis), springs cut to one joint by hand
  continuous, continuous, continuous), 4 waypoints, stages codesign, spool)'
