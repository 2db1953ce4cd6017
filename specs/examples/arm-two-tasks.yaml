# yaml-language-server: $schema=../schema.json
# One robot, two tasks, one set of springs (issue 24): the two-link arm's pick-and-place with a 5 kg box and a
# reach from low to high, weighted equally.
name: arm-two-tasks
description: >
  The two-link arm of arm-pick-place-payload.yaml does two jobs with the same parallel springs: the pick-and-place
  (4 s, the box carried from the pick to the place) and a reach from a low to a high posture and back (3 s). Each
  task is first co-designed alone; then one linear and one nonlinear spring per joint minimise the sum of both
  tasks' costs (11), both trajectories co-optimised with them. The report gives each task's cost with its own and
  with the shared springs, and the shared springs beside each task's own over the range each task visits.
stages: [tasks]
robot:
  urdf: ../robots/two-link-arm.urdf
  springs: all
  velocity_limit: urdf
tasks:
  - name: pick-place
    weight: 1.0
    period: 4.0
    waypoints:
      - {name: home, t: [0.0, 0.4], joints: [0.3, 1.2]}
      - {name: pick, t: [1.2, 1.6], position: [0.55, 0.0, -0.35]}
      - {name: place, t: [2.4, 2.8], position: [0.45, 0.0, 0.35]}
      - {name: home-again, t: [4.0, 4.0], joints: [0.3, 1.2]}
    payloads:
      - {name: box, from: pick, to: place, mass: 5.0, com: [0.05, 0.0, 0.0]}
  - name: reach-up
    weight: 1.0
    period: 3.0
    waypoints:
      - {name: low, t: [0.0, 0.3], joints: [-0.6, 1.0]}
      - {name: high, t: [1.5, 1.8], joints: [1.2, 0.4]}
      - {name: low-again, t: [3.0, 3.0], joints: [-0.6, 1.0]}
codesign:
  time_intervals: 20
  gauss_points: 3
  spring_intervals: 6
  lambda_nonlinear: 0.05
  lambda_sweep: [0.05]
  max_iterations: 400
