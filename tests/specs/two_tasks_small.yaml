# Two tasks sharing springs at reduced resolution (tests/stages/test_tasks_stage.py): the two-link arm, one task
# with a payload, one recorded.
name: two-tasks-small
stages: [tasks]
robot:
  urdf: ../../specs/robots/two-link-arm.urdf
  springs: all
  velocity_limit: none
tasks:
  - name: carry
    weight: 1.0
    period: 2.0
    waypoints:
      - {name: a, t: [0.0, 0.25], joints: [-0.5, 1.0]}
      - {name: b, t: [1.0, 1.25], joints: [0.6, 1.6]}
      - {name: a2, t: [2.0, 2.0], joints: [-0.5, 1.0]}
    payloads:
      - {name: box, from: a, to: b, mass: 2.0, com: [0.03, 0.0, 0.0]}
  - name: recorded
    weight: 0.5
    period: 1.0
    trajectory:
      file: two_tasks_small_motion.csv
codesign:
  time_intervals: 8
  gauss_points: 3
  spring_intervals: 4
  lambda_nonlinear: 0.05
  lambda_sweep: [0.05]
  max_iterations: 60
  spring_range: [[-1.5, 1.5], [0.1, 2.4]]
