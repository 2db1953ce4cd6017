# Issue 22 regression: a telescoping (revolute + prismatic) leg through codesign and spool, springs on both joints,
# the Fig. 7 stiffness constraint on the prismatic joint, a pass-through waypoint. Every number of the prismatic
# joint must be in m, m/s, N and N/m, and the verdict must be what its tables show.
name: telescoping-leg
description: A hip pitch joint and a telescoping shank (prismatic), springs on both; a stance-swing cycle.
robot:
  urdf: ../../specs/robots/telescoping-leg.urdf
  end_effector: end_effector
  springs: all
task:
  period: 1.0
  periodic: true
  waypoints:
    - {name: stance, t: [0.0, 0.25], joints: {hip: 0.3, telescope: 0.02}}
    - {name: push, t: [0.5, 0.5], joints: {hip: -0.3, telescope: 0.12}, stop: false}
    - {name: stance-again, t: [1.0, 1.0], joints: {hip: 0.3, telescope: 0.02}}
codesign:
  time_intervals: 8
  spring_intervals: 4
  lambda_nonlinear: 0.2
  lambda_sweep: [0.02, 0.2]
  sweep_joint: 2
  stiffness_constraint: {joint: 2, k_min: 50.0, at_waypoints: [stance, push]}
spool:
  joints:
    - {reduction_ratio: 1.0, anchor_distance: 0.15, max_radius: 0.05, pre_extension: 0.05, sized: pair}
    - {reduction_ratio: 20.0, anchor_distance: 0.15, max_radius: 0.05, pre_extension: 0.05, sized: pair}
limits:
  cable_bend_radius: 0.002
