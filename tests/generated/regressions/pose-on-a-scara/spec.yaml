name: pose-on-a-scara
task:
  period: 1.0
  periodic: true
  waypoints:
  - name: home
    t:
    - 0.0
    - 0.0
    joints:
    - 0.0
    - 0.5
    - 0.05
    - 0.0
  - name: place
    t:
    - 0.5
    - 0.5
    pose:
      position:
      - 0.3669077368200339
      - 0.34983527418440175
      - 0.25000000000000006
      rpy:
      - 0.0
      - -0.0
      - 1.7
  - name: home-again
    t:
    - 1.0
    - 1.0
    joints:
    - 0.0
    - 0.5
    - 0.05
    - 0.0
codesign:
  time_intervals: 4
  gauss_points: 2
  spring_intervals: 2
  max_iterations: 15
  lambda_sweep: []
robot:
  urdf: robot.urdf
  end_effector: end_effector
