name: spool-units-of-the-pairs-made
robot:
  urdf: robot.urdf
  end_effector: end_effector
task:
  period: 0.642
  periodic: true
  waypoints:
  - name: p1
    t: [0.0, 0.18342857142857144]
    joints: [1.7844668990509076, -0.40835953424779553]
  - name: p2
    t: [0.2751428571428572, 0.4585714285714286]
    joints: [1.63748181, -0.40835953424779553]
  - name: p3
    t: [0.5502857142857144, 0.5502857142857144]
    joints: [0.0, -0.433453145]
  - name: p4
    t: [0.642, 0.642]
    joints: [1.7844668990509076, -0.40835953424779553]
codesign:
  time_intervals: 7
  gauss_points: 3
  spring_intervals: 3
  max_iterations: 20
  lambda_sweep: []
  spring_range:
  - [-15.807963267948965, 15.807963267948965]
  - [-0.47737574628214413, -0.050210575688742376]
spool:
  design: linear
  trajectory: initial
  range: trajectory
  joints:
  - {reduction_ratio: 1.8809229359744704, anchor_distance: 0.2204227480602713, max_radius: 0.06210405029360554, pre_extension: 0.11217477419840902, sized: pair, shift_margin: 3.260445453094822}
  - {reduction_ratio: 1.25, anchor_distance: 0.28005202322971445, max_radius: 0.1160057007806777, pre_extension: 0.0630316943271818, sized: variable, shift_margin: 0.9526879262679829}
