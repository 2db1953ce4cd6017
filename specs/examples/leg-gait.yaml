# yaml-language-server: $schema=../schema.json
# Your own robot: a 2-DOF leg through a gait-like cycle in joint space, springs on both joints.
name: leg-gait
description: >
  One leg of the MIT Mini Cheetah (hip and knee pitch, hip fixed as on a test stand;
  specs/robots/README.md) swinging through a gait-like cycle given in joint space: touchdown,
  mid-stance, lift-off, mid-swing, touchdown again, passed through without stopping. Which parallel
  springs on the hip and the knee, and which timing between the phases, take the most torque off the
  motors? Table 2-style comparison: no, linear and nonlinear springs on the given and the
  co-optimised trajectory, then the spools that realise the nonlinear springs.
robot:
  urdf: ../robots/mini-cheetah-leg.urdf
  end_effector: end_effector
  springs: all
  effort_limit: urdf          # 18 N m hip, 28 N m knee (motor torque x gear ratio)
  velocity_limit: urdf        # 40 rad/s
  transmission: {hip: 6.0, knee: 9.33}   # the Mini Cheetah's gear ratios: torques at the motors too
  drives:                     # Cheetah-Software MiniCheetah.h: k_t 0.05 N m/A, R 0.173 Ohm, rotor 63e-6 kg m^2
    hip: {ratio: 6.0, torque_constant: 0.05, resistance: 0.173, rotor_inertia: 63.0e-6, efficiency: 0.9}
    knee: {ratio: 9.33, torque_constant: 0.05, resistance: 0.173, rotor_inertia: 63.0e-6, efficiency: 0.9}
task:
  period: 0.6                 # s, a trot stride of the Mini Cheetah's order
  periodic: true
  waypoints:                  # joint angles [rad]; stop: false passes through them at a free speed
    - {name: touchdown, t: [0.0, 0.0], joints: {hip: 0.35, knee: 1.0}, stop: false}
    - {name: mid-stance, t: [0.15, 0.15], joints: {hip: 0.0, knee: 1.25}, stop: false}
    - {name: lift-off, t: [0.3, 0.3], joints: {hip: -0.35, knee: 1.05}, stop: false}
    - {name: mid-swing, t: [0.45, 0.45], joints: {hip: 0.0, knee: 2.0}, stop: false}
    - {name: touchdown-again, t: [0.6, 0.6], joints: {hip: 0.35, knee: 1.0}, stop: false}
codesign:
  time_intervals: 24          # N_t: 25 ms per interval
  spring_intervals: 6
  lambda_nonlinear: 0.2
  spring_range: [[-0.7, 0.7], [0.7, 2.3]]   # rad, hip and knee: the cycle's span with margin
  lambda_sweep: [0.02, 0.2, 2.0]
  sweep_joint: 2              # the knee
  objective: joule            # the motors' copper loss, rotors in the dynamics: effort's springs cost this leg energy
spool:
  design: nonlinear
  trajectory: optimal
  joints:
    - {reduction_ratio: 1.0, anchor_distance: 0.08, max_radius: 0.03, pre_extension: 0.05, sized: pair}
    - {reduction_ratio: 1.0, anchor_distance: 0.08, max_radius: 0.03, pre_extension: 0.05, sized: pair}
validate:                     # the co-designed leg in MuJoCo, closed loop, nominal and perturbed
  cycles: 3
  perturbations:
    samples: 8
    seed: 1
    link_mass: 0.1            # +-10 %
    spring: 0.05              # a spring constant +-5 % off its nominal
    damping: [0.0, 0.01]      # N m s/rad: Cheetah-Software's joint damping 0.01
    friction: [0.0, 0.2]      # N m: its joint dry friction 0.2
limits:
  cable_bend_radius: 0.002    # m, a 1 mm steel cable
notes:
  task.period: Not from a paper; a stride of 0.6 s is of the order of the Mini Cheetah's trot.
  task.waypoints: >
    A gait-like cycle chosen for the example (not measured): the hip swings +-0.35 rad and the knee
    flexes to 2 rad in swing; the leg hangs from a fixed hip, so the ground's reaction in stance is
    not modelled.
  robot.transmission: The Mini Cheetah's hip and knee gear ratios (Cheetah-Software MiniCheetah.h).
  robot.drives: >
    Cheetah-Software MiniCheetah.h gives the motor's torque constant (0.05 N m/A), winding resistance (0.173 Ohm)
    and the gear ratios; the rotor inertia 63e-6 kg m^2 is specs/robots/README.md's; the planetary gearbox's
    efficiency (0.9) is not published: a choice.
  codesign.objective: >
    The rotors' reflected inertia (2.3e-3 kg m^2 at the hip, 5.5e-3 at the knee) is of the leg's own order, so
    springs co-designed for C (11) make the trajectory faster and cost energy (0.445 J a cycle against 0.282 J
    without springs); minimising the copper loss with the rotors in the dynamics saves it (README).
  validate.perturbations: >
    Masses +-10 % and springs +-5 % as a built leg may differ; the joint damping and dry friction ranges end at
    Cheetah-Software's simulation values (0.01 N m s/rad, 0.2 N m).
