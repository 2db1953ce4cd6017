# yaml-language-server: $schema=../schema.json
# Your own robot: a 6-DOF arm doing a pick-and-place cycle from Cartesian poses, springs on two joints.
name: ur5e-pick-place
description: >
  A Universal Robots UR5e (specs/robots/README.md) picks at one side of its base and places at the
  other, tool pointing down, and returns home, every 6 s. Parallel springs only on the two joints
  that carry the arm against gravity, the shoulder lift and the elbow; the base and the wrists have
  none. How much actuator torque do co-designed springs save, and what spools realise them?
robot:
  urdf: ../robots/ur5e.urdf
  end_effector: end_effector
  springs: [shoulder_lift_joint, elbow_joint]
  effort_limit: urdf          # 150 N m (base, shoulder, elbow), 28 N m (wrists)
  velocity_limit: urdf        # pi rad/s
  ik: numeric
  drives:                     # illustrative (UR publishes no motor data): a 100:1 harmonic drive on every joint
    all: {ratio: 101.0, torque_constant: 0.13, resistance: 0.5, rotor_inertia: 3.0e-5, efficiency: 0.8, continuous_torque: 1.2}
task:
  period: 6.0
  periodic: true
  initial_guess: [0.0, -1.57, 1.57, -1.57, -1.57, 0.0]   # the UR5e's usual home: the IK starts there
  waypoints:                  # tool down: roll pi about the base x axis
    - {name: home, t: [0.0, 0.5], pose: {position: [0.40, 0.00, 0.40], rpy: [3.14159265, 0.0, 0.0]}}
    - {name: pick, t: [2.0, 2.5], pose: {position: [0.45, -0.35, 0.15], rpy: [3.14159265, 0.0, 0.0]}}
    - {name: place, t: [4.0, 4.5], pose: {position: [0.45, 0.35, 0.15], rpy: [3.14159265, 0.0, 0.0]}}
    - {name: home-again, t: [6.0, 6.0], pose: {position: [0.40, 0.00, 0.40], rpy: [3.14159265, 0.0, 0.0]}}
codesign:
  time_intervals: 12          # N_t: 0.5 s per interval
  spring_intervals: 6
  lambda_nonlinear: 0.2
  # the trajectory's joint ranges (and the two springs' ranges), around the IK of the waypoints [rad]
  spring_range: [[-1.2, 1.6], [-4.2, -2.6], [0.6, 2.2], [-0.6, 1.5], [-2.2, -0.9], [0.4, 3.1]]
  lambda_sweep: [0.02, 0.2, 2.0]
  sweep_joint: 2              # the shoulder lift
spool:
  design: nonlinear
  trajectory: optimal
  joints:                     # one per sprung joint: shoulder lift, elbow
    - {reduction_ratio: 1.0, anchor_distance: 0.2, max_radius: 0.08, pre_extension: 0.2, sized: pair}
    - {reduction_ratio: 1.0, anchor_distance: 0.2, max_radius: 0.08, pre_extension: 0.2, sized: pair}
  cable: {diameter: 0.002, bend_radius: 0.02, friction: 0.003}   # a 2 mm 7x19 steel cable over guide pulleys
  part:
    bore: {diameter: 0.02, key: keyway}   # the spools slide onto a keyed 20 mm shaft beside the joint
validate:
  cycles: 2
  perturbations: {samples: 6, seed: 2, link_mass: 0.1, spring: 0.05, damping: [0.0, 0.5], friction: [0.0, 2.0]}
limits:
  min_wall: 0.0015            # m, what a machined aluminium spool keeps between groove, bore and anchor pocket
notes:
  robot.drives: >
    UR publishes neither motor nor gearbox data; a 101:1 harmonic drive with a small servo motor on every
    joint is a choice of the example's order (its continuous 1.2 N m at the motor is 121 N m at the joint).
  spool.cable: A 2 mm 7x19 stainless cable (bend radius about 10 diameters) turned by guide pulleys on bearings.
  validate.perturbations: Joint friction up to 2 N m and damping up to 0.5 N m s/rad are of a harmonic drive's order.
  task.waypoints: A pick-and-place cycle chosen for the example; the poses keep the tool pointing down.
  task.initial_guess: >
    The UR5e's joint space has many solutions per pose; starting the IK from UR's usual home picks the
    elbow-up, wrist-down branch, and every later waypoint takes the solution nearest to the previous one.
