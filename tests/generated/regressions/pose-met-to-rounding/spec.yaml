name: pose-met-to-rounding
robot:
  urdf: robot.urdf
  end_effector: end_effector
task:
  period: 0.857248794291514
  periodic: true
  waypoints:
  - name: p1
    t: [0.0, 0.2857495980971713]
    joints: [-1.1689355050913348, 0.3333333333333333]
  - name: p2
    t: [0.428624397145757, 0.428624397145757]
    pose:
      position: [0.39326155074109537, 0.5634563008821719, 0.17687307507886468]
      quaternion: [0.18398982676716916, 0.9005759864129615, -0.34186787059576285, 0.19554282241193977]
    stop: false
  - name: p3
    t: [0.857248794291514, 0.857248794291514]
    joints: [-1.1689355050913348, 0.3333333333333333]
codesign:
  time_intervals: 6
  gauss_points: 2
  spring_intervals: 4
  max_iterations: 15
  lambda_sweep: []
  spring_range:
  - [-12.666370614359172, 12.666370614359172]
  - [-12.666370614359172, 12.666370614359172]
