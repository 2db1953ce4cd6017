# yaml-language-server: $schema=../schema.json
# The PNSA's own application (Braun 2018, Sec. V) from a recorded gait cycle: which parallel knee spring a walking
# cycle asks for, a spool that realises it, and whether a PNSA can emulate it.
name: knee-gait-recorded
description: >
  A parallel spring for the knee of an exoskeleton or prosthesis, designed on one normative gait cycle instead of
  waypoints: the knee flexion angle and the internal knee moment of healthy adults walking at their own speed
  (Bovi et al. 2011, specs/examples/data/knee-gait-bovi2011.csv, per kg of body mass). The recorded moment is the
  joint torque the actuator and the spring share (u0 of (12)); the samples are fitted by a smoothing spline on the
  co-design's grid, and Table 2's three springs (none, linear, nonlinear) are designed on that motion. The spool
  stage cuts the nonlinear spring as a pair of noncircular spools; the emulation stage asks a PNSA with Braun's
  geometry, its springs twelve times stiffer (the knee moment is about twelve times the prototype's torque), to
  deliver the same spring through its slider.
stages: [spool, emulation]
actuator:                     # Braun 2018 Figs. 5-6, every force scaled by 12 (leaf I, k_e, F_e0, k_c)
  leaf: {L0: 0.077, E: 200.0e+9, I: 139.2e-12}
  extension_spring: {k_e: 16320.0, F_e0: 840.0}
  cam: {R: 0.016, r: 0.006, k_c: 262800.0}
  a: 0.0873                   # m, the calibration of specs/paper/braun2018-pnsa.yaml
  e: 0.425
mechanism:
  q_m_max: 0.95
robot:
  urdf: ../robots/knee.urdf
  end_effector: end_effector
task:
  period: 1.10                # s, the stride time of the recorded adults (Bovi et al. 2011)
  body_mass: 68.5             # kg, their mean body mass: the file's moments are per kg
  trajectory:
    file: data/knee-gait-bovi2011.csv
    angles: deg
    scale: {knee_torque: -1.0}   # the file's moment is extensor-positive; the URDF's knee flexes positive
codesign:
  time_intervals: 50
  gauss_points: 4
  spring_intervals: 8
  spring_range: [[0.06, 1.12]]   # rad, the range the cycle visits (3.8..63.4 deg), a little wider
  lambda_nonlinear: 0.1       # s rad^4: smooth enough for a convex spool (at 0.001 the spring saves more, see notes)
  lambda_sweep: [0.001, 0.01, 0.1]
spool:
  design: nonlinear
  joints:
    - {reduction_ratio: 1.0, anchor_distance: 0.15, max_radius: 0.05, pre_extension: 0.2, sized: pair}
  cable: {diameter: 0.002, bend_radius: 0.02, friction: 0.003}
emulation:
  joint: knee
  design: nonlinear
  transmission: {ratio: 0.6, joint_offset: auto, preload: -4.3}   # Nm: the middle of the spring's -6.7..-2.0 Nm
  tolerance: 0.5              # Nm, about 2 % of the 28.6 Nm peak knee moment
  slider_range: [0.0, 0.95]
limits:
  slider_force: 2000.0        # N, a ball-screw drive for a twelve-times stiffer PNSA
  slider_speed: 0.1
notes:
  robot.urdf: >
    A single knee joint; its shank inertia does not enter, because the recorded knee moment replaces the inverse
    dynamics of that joint (task.trajectory's knee_torque column).
  task.trajectory: >
    Bovi G, Rabuffetti M, Mazzoleni P, Ferrarin M, Gait & Posture 33(1):6-13, 2011: the adult group's mean knee
    flexion angle and moment at self-selected speed, from the paper's supplementary table, every 2 % of the cycle
    (no digitising: the table's numbers, rounded to 0.01 deg and 0.001 N m/kg). The cycle's ends differ by 0.9 deg;
    the periodic spline closes it.
  actuator: >
    Braun's prototype delivers about 1 Nm; scaling its leaf, extension and cam springs by 12 scales its torque by
    12 at the same geometry (and its slider force too). No such PNSA was built.
  emulation.transmission: >
    The PNSA turns 0.6 rad per joint radian; a constant -4.3 Nm preload carries the middle of the spring's torque,
    and the PNSA sits at its origin where the spring's torque equals it.
  codesign.lambda_nonlinear: >
    At 0.001 s rad^4 the nonlinear spring saves 48 % of C (11) on this cycle, but its torque curve bends back on
    itself and no convex spool pair can be cut for it (spool_realisable fails, at 0.01 too); 0.1 gives a spool
    and 22 %. The lambda sweep (Fig. 6) shows the springs in between.
