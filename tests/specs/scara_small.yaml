# Issue 22 regression: a SCARA (prismatic quill) through codesign, spool and emulation (the paper PNSA on the elbow),
# pose waypoints with a tool yaw, a pass-through waypoint, the stiffness constraint on the quill, slider limits.
name: scara-pick-place
description: A SCARA picks and places with a tool yaw; springs on the elbow and the quill; the elbow spring emulated by the paper PNSA.
robot:
  urdf: ../../specs/robots/scara.urdf
  end_effector: end_effector
  springs: [elbow, quill]
  ik: numeric
task:
  period: 2.0
  periodic: true
  initial_guess: [0.3, 1.2, 0.05, 0.0]
  waypoints:
    - {name: home, t: [0.0, 0.25], pose: {position: [0.35, 0.25, 0.15], rpy: [0.0, 0.0, 0.0]}}
    - {name: pick, t: [0.75, 1.0], pose: {position: [0.45, -0.15, 0.08], rpy: [0.0, 0.0, 0.5]}}
    - {name: place, t: [1.5, 1.5], position: [0.30, 0.30, 0.12], stop: false}
    - {name: home-again, t: [2.0, 2.0], pose: {position: [0.35, 0.25, 0.15], rpy: [0.0, 0.0, 0.0]}}
codesign:
  time_intervals: 8
  spring_intervals: 4
  lambda_nonlinear: 0.2
  lambda_sweep: [0.02, 0.2, 2.0]
  sweep_joint: 2
  spring_range: joint_limits
  stiffness_constraint: {joint: 3, k_min: 20.0, at_waypoints: [pick]}
spool:
  joints:
    - {reduction_ratio: 1.0, anchor_distance: 0.15, max_radius: 0.05, pre_extension: 0.05, sized: pair}
    - {reduction_ratio: 20.0, anchor_distance: 0.15, max_radius: 0.05, pre_extension: 0.05, sized: pair}
actuator:
  leaf: {L0: 0.077, E: 200.0e+9, I: 11.6e-12}
  extension_spring: {k_e: 1360.0, F_e0: 70.0}
  cam: {R: 0.016, r: 0.006, k_c: 21900.0}
  a: 0.0873
  e: 0.425
mechanism:
  q_m_max: 0.95
emulation:
  joint: elbow
  transmission: {ratio: 0.5, joint_offset: auto, preload: 0.0}
  slider_range: [0.0, 0.95]
  tolerance: 0.05
limits:
  slider_force: 200.0
  slider_speed: 0.1
