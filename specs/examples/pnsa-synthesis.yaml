# yaml-language-server: $schema=../schema.json
# Synthesise the actuator (issue 27): which PNSA geometry and transmission emulate the programmable-spring
# example's co-designed shoulder spring with the least slider energy, within the drive's force and speed?
# This spec is the starting design (the paper's PNSA and the hand-picked transmission of
# specs/examples/pnsa-programmable-spring.yaml, at a resolution where a trial takes about a second);
# the study searches nine of its values:
#
#   pnsa optimize specs/examples/pnsa-synthesis.yaml --objective emulation.slider_energy_emulation \
#     --param actuator.leaf.L0=0.06:0.10 --param actuator.a=0.05:0.12 --param actuator.e=0.2:0.6:log \
#     --param actuator.cam.k_c=15000:30000:log --param actuator.extension_spring.k_e=800:2500:log \
#     --param actuator.extension_spring.F_e0=40:100 --param emulation.transmission.ratio=0.4:0.8 \
#     --param emulation.transmission.joint_offset=-0.6:-0.2 --param emulation.transmission.preload=5:7.5 \
#     --trials 200 --workers 2 --seed 1
#
# Every trial runs calibration (none here: the spec's values are used as given), codesign (the same for every
# trial: a cache hit after the first) and emulation; its verdict (limits.slider_force, limits.slider_speed, the
# spring met within emulation.tolerance, a continuous schedule, ...) is the constraint.
name: pnsa-synthesis
description: >
  The PNSA of Braun 2018 synthesised for the shoulder of Schmit & Okada's arm: leaf length, lever arms,
  cam and extension springs and the joint transmission chosen by a design study (pnsa optimize) so that the
  slider schedule q_m(q_j) delivers the co-designed nonlinear spring on the Table 1 task with the least
  slider energy per cycle, within the slider drive's force and speed.
stages: [emulation]           # and what it needs: calibration, codesign
actuator:                     # Braun 2018 Figs. 5-6 (specs/paper/braun2018-pnsa.yaml)
  leaf: {L0: 0.077, E: 200.0e+9, I: 11.6e-12}
  extension_spring: {k_e: 1360.0, F_e0: 70.0}
  cam: {R: 0.016, r: 0.006, k_c: 21900.0}
  a: 0.0873                   # m, calibrated (exact model) by specs/paper/braun2018-pnsa.yaml
  e: 0.425                    # m, likewise
mechanism:
  q_m_max: 0.95               # the largest slider position modelled
robot:
  urdf: ../robots/schmit2012-arm.urdf
  end_effector: end_effector
  velocity_limit: urdf
task:                         # Schmit & Okada 2012, Table 1
  period: 20.0
  elbow: up
  periodic: true
  waypoints:
    - {name: p1, t: [0.0, 1.0], position: [0.30, 0.10, 0.20]}
    - {name: p2, t: [5.0, 6.0], position: [0.60, 0.80, 0.40]}
    - {name: p3, t: [10.0, 11.0], position: [-0.50, -0.40, 0.70]}
    - {name: p4, t: [15.0, 16.0], position: [-0.50, 1.00, 1.20]}
    - {name: p5, t: [20.0, 20.0], position: [0.30, 0.10, 0.20]}
codesign:
  time_intervals: 40
  gauss_points: 4
  spring_intervals: 6
  lambda_nonlinear: 0.2
  spring_range: joint_limits
  lambda_sweep: []
emulation:
  joint: shoulder
  design: nonlinear
  trajectory: optimal
  transmission:
    ratio: 0.563              # PNSA angle per shoulder angle
    joint_offset: -0.4056     # rad: the shoulder's 0.536..1.457 rad map to q = 0.53..1.05 rad
    preload: 6.36             # Nm, a constant-torque counterbalance beside the PNSA
  slider_range: [0.0, 0.95]  # the largest slider position the exact model allows (C.6: no leaf is left at 1)
  tolerance: 0.01             # Nm
  joint_motor: {efficiency: 0.7, resistance: 1.0, torque_constant: 3.0}
  slider_energy_weight: 4.5   # N m s: k_t^2 / (2 R), a joule of slider energy counts like a joule of copper loss
  program_intervals: 4        # the programmable law far coarser than the example's 40: its SLSQP is most of a trial
  map_q_points: 65            # the exact torque map over the PNSA's angles (97 in the example)
  co_optimise: false          # the study judges the emulation, not the trajectory
limits:
  slider_force: 200.0         # N, a small ball-screw drive
  slider_speed: 0.1           # m/s
notes:
  actuator.a: The calibration of specs/paper/braun2018-pnsa.yaml (docs/paper-notes.md); the paper gives no a.
  actuator.e: Likewise.
  emulation.transmission: >
    Neither paper has one. The shoulder spring (3.5..6.1 Nm, stiffness 1.3..4.5 Nm/rad) has no zero on
    the task, and an unpreloaded PNSA's torque vanishes at its origin for every slider position (C.6), so
    a constant preload carries the mean torque and the PNSA works off its origin on its stiff branch,
    where its slider moves the torque in a band of about 1 Nm. ratio, offset and preload come from a
    search of the share of the cycle the spring lies in that band (docs/paper-notes.md).
  emulation.joint_motor: Illustrative (neither paper gives one); C (11) does not depend on it.
  limits.slider_force: Illustrative; the PNSA's slider force stays near 20 N on this task.
