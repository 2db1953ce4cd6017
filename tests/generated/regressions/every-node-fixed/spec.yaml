name: every-node-fixed
task:
  period: 1.0
  periodic: true
  waypoints:
  - name: p1
    t:
    - 0.0
    - 0.25
    joints:
    - 0.2
  - name: p2
    t:
    - 0.5
    - 0.75
    joints:
    - 0.8
  - name: p3
    t:
    - 1.0
    - 1.0
    joints:
    - 0.2
codesign:
  time_intervals: 4
  gauss_points: 2
  spring_intervals: 2
  max_iterations: 15
  lambda_sweep: []
robot:
  urdf: robot.urdf
  end_effector: end_effector
