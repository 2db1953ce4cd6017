# yaml-language-server: $schema=../schema.json
# A payload that comes and goes: a two-link arm carries 5 kg out and returns empty (after Marchal et al. 2024's
# calibrated arm task), with a parallel spring on each joint.
name: arm-pick-place-payload
description: >
  A two-link arm in a vertical plane picks a 5 kg box at a low shelf, lifts it to a higher one and returns empty.
  The box is carried from the moment the arm leaves the pick to the moment it leaves the place (task.payloads,
  from/to); the inverse dynamics carry it exactly in that window and not outside. Parallel springs on the
  shoulder and the elbow are co-designed with the trajectory (Table 2's six designs). The springs must serve the
  loaded and the empty half of the cycle alike; the effort limits are checked with the payload.
robot:
  urdf: ../robots/two-link-arm.urdf
  end_effector: end_effector
  springs: all
  velocity_limit: urdf
task:
  period: 4.0
  periodic: true
  waypoints:
    - {name: home, t: [0.0, 0.4], joints: [0.3, 1.2]}
    - {name: pick, t: [1.2, 1.6], position: [0.55, 0.0, -0.35]}
    - {name: place, t: [2.4, 2.8], position: [0.45, 0.0, 0.35]}
    - {name: home-again, t: [4.0, 4.0], joints: [0.3, 1.2]}
  payloads:
    - {name: box, from: pick, to: place, mass: 5.0, com: [0.05, 0.0, 0.0], inertia: [0.01, 0.01, 0.01, 0.0, 0.0, 0.0]}
codesign:
  time_intervals: 40
  gauss_points: 3
  spring_intervals: 6
  lambda_nonlinear: 0.05
  lambda_sweep: [0.01, 0.05, 0.2]
notes:
  robot.urdf: >
    specs/robots/two-link-arm.urdf, written for this example (0.40 m / 2.0 kg and 0.35 m / 1.2 kg links, a
    0.3 kg gripper); Marchal et al. 2024 give the task (5 kg out, empty back), not their arm's numbers.
  task.payloads: >
    The box hangs 5 cm beyond the gripper frame, a 0.2 m cube of 5 kg (inertia 0.01 kg m^2 per axis about its
    centre); it changes hands as the arm leaves a waypoint, so the arm rests empty at the pick and loaded at the place.
