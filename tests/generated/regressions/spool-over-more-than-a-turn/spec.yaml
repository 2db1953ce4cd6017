name: spool-over-more-than-a-turn
task:
  period: 1.0
  periodic: true
  waypoints:
  - name: p1
    t:
    - 0.0
    - 0.0
    joints:
    - -1.0
  - name: p2
    t:
    - 0.5
    - 0.5
    joints:
    - 1.0
  - name: p3
    t:
    - 1.0
    - 1.0
    joints:
    - -1.0
codesign:
  time_intervals: 4
  gauss_points: 2
  spring_intervals: 2
  max_iterations: 15
  lambda_sweep: []
spool:
  range: spring
  points: 31
  outline_points: 91
  check_points: 31
  joints:
  - reduction_ratio: 2.0
    anchor_distance: 0.25
    max_radius: 0.125
robot:
  urdf: robot.urdf
  end_effector: end_effector
