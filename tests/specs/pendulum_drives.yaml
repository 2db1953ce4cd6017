# Issue 25 fixture: the 1-joint pendulum of specs/robots swinging between two stops, a spring on its pivot, a drive
# (ratio 50, 0.05 N m/A, 0.8 Ohm, a 2e-5 kg m^2 rotor, gearbox 0.9), the energy and the MuJoCo validation of the design.
name: pendulum-drives
description: A pendulum swung between two stops every 2 s, with a parallel spring and an electric drive, checked in MuJoCo.
stages: [codesign, validate]
robot:
  urdf: ../../specs/robots/pendulum.urdf
  end_effector: end_effector
  drives:
    all: {ratio: 50.0, torque_constant: 0.05, resistance: 0.8, rotor_inertia: 2.0e-5, efficiency: 0.9, continuous_torque: 0.1}
task:
  period: 2.0
  periodic: true
  waypoints:
    - {name: left, t: [0.0, 0.25], joints: [-0.8]}
    - {name: right, t: [1.0, 1.25], joints: [0.9]}
    - {name: left-again, t: [2.0, 2.0], joints: [-0.8]}
codesign:
  time_intervals: 8
  spring_intervals: 4
  lambda_nonlinear: 0.02
  spring_range: [[-1.2, 1.2]]
  lambda_sweep: [0.02]
validate:
  cycles: 2
  perturbations: {samples: 3, seed: 3, link_mass: 0.1, spring: 0.05, friction: [0.0, 0.01], damping: [0.0, 0.002]}
