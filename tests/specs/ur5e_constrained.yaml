# Issue 22 regression: 'factor blocks differ from the blocks this solver was set up with' on a 6-joint arm with springs
# on two joints and the stiffness constraint on one of them (specs/examples/ur5e-pick-place.yaml, a 250-iteration cap).
name: ur5e-constrained
description: 'Issue 22 regression: a 6-joint arm with springs on two joints and the
  Fig. 7 stiffness constraint on the shoulder.'
robot:
  urdf: ../../specs/robots/ur5e.urdf
  end_effector: end_effector
  springs:
  - shoulder_lift_joint
  - elbow_joint
  effort_limit: urdf
  velocity_limit: urdf
  ik: numeric
task:
  period: 6.0
  periodic: true
  initial_guess:
  - 0.0
  - -1.57
  - 1.57
  - -1.57
  - -1.57
  - 0.0
  waypoints:
  - name: home
    t:
    - 0.0
    - 0.5
    pose:
      position:
      - 0.4
      - 0.0
      - 0.4
      rpy:
      - 3.14159265
      - 0.0
      - 0.0
  - name: pick
    t:
    - 2.0
    - 2.5
    pose:
      position:
      - 0.45
      - -0.35
      - 0.15
      rpy:
      - 3.14159265
      - 0.0
      - 0.0
  - name: place
    t:
    - 4.0
    - 4.5
    pose:
      position:
      - 0.45
      - 0.35
      - 0.15
      rpy:
      - 3.14159265
      - 0.0
      - 0.0
  - name: home-again
    t:
    - 6.0
    - 6.0
    pose:
      position:
      - 0.4
      - 0.0
      - 0.4
      rpy:
      - 3.14159265
      - 0.0
      - 0.0
codesign:
  time_intervals: 12
  spring_intervals: 6
  lambda_nonlinear: 0.2
  spring_range:
  - - -1.2
    - 1.6
  - - -4.2
    - -2.6
  - - 0.6
    - 2.2
  - - -0.6
    - 1.5
  - - -2.2
    - -0.9
  - - 0.4
    - 3.1
  lambda_sweep:
  - 0.2
  - 2.0
  sweep_joint: 2
  stiffness_constraint:
    joint: 2
    k_min: 30.0
    at_waypoints:
    - pick
    - place
  max_iterations: 250
