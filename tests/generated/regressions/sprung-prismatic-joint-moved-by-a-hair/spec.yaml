name: sprung-prismatic-joint-moved-by-a-hair
task:
  period: 1.0
  periodic: true
  waypoints:
  - name: p1
    t:
    - 0.0
    - 0.25
    joints:
    - 0.1
    - 0.05
  - name: p2
    t:
    - 0.5
    - 0.5
    joints:
    - 0.100000005
    - 0.15
  - name: p3
    t:
    - 1.0
    - 1.0
    joints:
    - 0.1
    - 0.05
codesign:
  time_intervals: 8
  gauss_points: 2
  spring_intervals: 3
  max_iterations: 15
  lambda_sweep: []
  spring_range:
  - - 0.01
    - 0.19
  - - 0.0
    - 0.2
robot:
  urdf: robot.urdf
  end_effector: end_effector
