"""Every solver tolerance, iteration cap and default grid size used by the numerics, named, in one place.

Each section belongs to one numeric package; the constant's comment says what it bounds and why
the value is enough. Grid sizes here are defaults; a spec may override the ones it exposes.
"""

# --- analytic PNSA model (mechanisms/closed_form.py) -------------------------------------------
# Relative step of the central differences the analytic stage uses to cross-check closed forms.
ANALYTIC_FD_REL_STEP = 1e-4
# Brent root tolerance on q_m when the stiffness zero crossing is located numerically.
ANALYTIC_ROOT_XTOL = 1e-12

# --- springs (springs/hermite.py, cost.py, qp.py, kkt.py) --------------------------------------
# Points this far outside [x_min, x_max] (relative to the range) are clamped onto it instead of
# rejected: a range computed as min/max of the samples may miss them by a rounding error, and a
# trajectory the optimiser holds on its range bound (3) comes back from the Hermite nodes (32) up to
# ~1e-10 of the range beyond it (seen on the UR5e example; the bound itself is met to rounding).
HERMITE_RANGE_REL_TOL = 1e-9
# A spring's stacked least-squares matrix [sqrt(mu) L; A] counts as rank deficient (K + G singular)
# when a pivoted-QR diagonal falls below this times ||A|| + sqrt(mu) ||L||; rounding alone gives
# ~1e-15 of that, true directions stay >~1e-6 of it up to lambda ~ 1e14.
SPRING_RANK_RTOL = 1e-10
# A joint whose trajectory samples span at most this fraction of its spring range (3 urad of a 3 rad range, 0.2 um
# of 0.2 m) holds its spring at one angle: the samples give its torque there and no stiffness. The least-squares
# slope over such a span is the torque the trajectory's timing explains divided by it (a 1e-8 rad hair gave
# 1e8 Nm/rad springs), not a property of any spring; the profile is then the constant one (springs/cost.py).
# Joints that move at all in a design move by far more (the paper arm's by > 1 rad).
SPRING_REST_RTOL = 1e-6
# OSQP only guesses the active set of the stiffness QP (the exact solve follows), so a modest
# accuracy suffices; the problem is whitened (P = I), so ADMM converges in tens of iterations.
QP_OSQP_EPS = 1e-7
QP_OSQP_MAX_ITER = 20000
# Relative tolerance of the KKT check (76)-(79) after the exact equality-constrained solve: primal
# violation / (|A_r| |v| + |b_r|), negative multiplier / (|v| / |A_r|), stationarity residual.
QP_KKT_RTOL = 1e-9
# Singular values of the active rows below this fraction of the largest count as zero: stiffness bounds at (nearly)
# one joint angle are one bound (measured: rows 1e-9 rad apart gave 'inconsistent' at exact rank; 1e-7 apart are
# resolved either way)
QP_ACTIVE_RANK_RTOL = 1e-8
# Active-set corrections (drop a negative multiplier / add a violated row) allowed after OSQP's guess.
QP_ACTIVE_SET_MAX_CHANGES = 50
# Rows whose |infeasibility certificate| exceeds this fraction of its maximum are named as conflicting.
QP_INFEASIBILITY_CERT_RTOL = 1e-4
# Relaxation of the strict KKT inequalities (82)-(83) in the active-set enumeration (kkt.py), and
# the largest m it accepts (2^20 small solves is already minutes).
KKT_ENUM_RTOL = 1e-9
KKT_ENUM_MAX_CONSTRAINTS = 20

# --- robot and trajectory (robot/, trajectory/) ------------------------------------------------
# Geometry checks of the yaw-pitch-pitch arm read from a URDF [m]: URDF numbers are printed with
# 9 significant digits, so 1e-9 m is far above rounding and far below any real misalignment.
ROBOT_GEOMETRY_TOL = 1e-9
# FK(IK(p)) must return p to this distance [m]; the closed form is exact to ~1e-15 m.
ROBOT_IK_FK_TOL = 1e-9
# Numeric IK (robot/numeric_ik.py), damped least squares with adaptive damping (Nielsen's rule).
# Newton stops once the task error is below these [m], [rad]: FK of a metre-scale chain rounds at
# ~1e-16-1e-15 m, so 1e-14 is reached by the quadratic steps (measured: 2e-15-1e-14 on the example
# robots) and leaves q within ~1e-12 rad of the exact root away from singularities, what the 1e-9 rad
# cross-check against the closed form needs (stopping at 1e-12 m, the worst of 300 random points on
# the paper arm was 9.9e-10 rad off the closed form: at the edge of that bound).
ROBOT_NIK_STOP_POS = 1e-14
ROBOT_NIK_STOP_ANG = 1e-14
# A waypoint counts as reached when the best attempt ends within these [m], [rad] (the closed form's
# FK check uses the same 1e-9 m). Between stop and accept sit targets on the workspace boundary, where
# the Jacobian loses rank and Newton converges only linearly.
ROBOT_NIK_ACCEPT_POS = ROBOT_IK_FK_TOL
ROBOT_NIK_ACCEPT_ANG = 1e-9
# Levenberg-Marquardt iterations per attempt; generic targets converge in 5-30 (about 20 on average
# from the seeded restarts), targets at the reach boundary in up to ~100 (linear rate there); an
# unreachable one usually stops earlier, on a stalled step.
ROBOT_NIK_MAXITER = 300
# Initial damping as a fraction of max diag(J^T J) (Nielsen's tau; small = start close to Gauss-Newton).
ROBOT_NIK_DAMPING_TAU = 1e-3
# Damping beyond this times max diag(J^T J) means every step is being rejected (steps ~1e-30 of the
# gradient step): the attempt has stalled and stops.
ROBOT_NIK_MAX_DAMPING = 1e30
# A step shorter than this (relative to |q| + this) means the iteration has stalled: a local minimum
# of the task error (an unreachable target or a joint limit in the way).
ROBOT_NIK_XTOL = 1e-14
# Orientation rows of a pose residual are weighted by the arm's reach [m/rad], so 1 rad of orientation
# error counts like the tip displacement it would cause; this floor keeps a tiny robot's weight sane.
ROBOT_NIK_MIN_REACH = 1e-3
# Deterministic restarts, tried besides the reference start for every waypoint (the nearest solution
# is picked among all): this many seeds drawn uniformly within the joint limits (q_ref +- pi for a
# continuous joint) from a fixed generator seed. 16 cover the paper arm's 2 branches and the UR5e's 8
# (whole turns are handled separately) with room; the cost is 17 attempts per waypoint.
ROBOT_NIK_RESTARTS = 16
ROBOT_NIK_SEED = 20120508
# Redundancy (nearest-to-reference rule): SQP steps stop when shorter than this [rad or m] (the nearest
# solution is then located to about this), or after the cap; measured 5-8 steps (at most 19, with joints
# arriving on bounds) on the Panda, UR5e and the 4-DOF arm.
ROBOT_NIK_NULL_TOL = 1e-10
ROBOT_NIK_NULL_MAXITER = 200
# Below this step length [rad or m] a least-distance step is kept without checking that it brought q
# nearer: the check's rounding (re-projection leaves ~1e-14 rad, times |q - q_ref| ~ 1) exceeds the
# gain (~ step^2) there, and the step itself is accurate to rounding.
ROBOT_NIK_NULL_TRUST = 1e-6
# Central-difference step [rad or m] of the Jacobian for the curvature term of the SQP Hessian: error
# ~ step^2 (truncation) + 1e-16 / step (rounding) ~ 1e-10 relative; the Hessian only shapes the step,
# whose effect is checked, so it needs no more.
ROBOT_NIK_HESSIAN_STEP = 1e-5
# Far from the nearest solution the Hessian of the Lagrangian can be nearly singular on the solution
# set's tangent space; its eigenvalues there are lifted to at least this (the identity's are 1), which
# bounds a step to 1 / this times the first-order least-distance step.
ROBOT_NIK_SQP_MIN_CURVATURE = 0.2
# Two solutions whose distances to q_ref differ by less than this [rad or m] are the same root found
# twice (they agree to ~1e-12 after the refinement); the earlier attempt is reported.
ROBOT_NIK_SAME_ROOT = 1e-9
# A nearest-solution step is halved at most down to this fraction of itself (10 halvings) before the
# refinement stops: by then the quadratic model has failed and the solution is kept as it is.
ROBOT_NIK_MIN_STEP_FRACTION = 2.0**-10
# Newton re-projection steps after one SQP step (quadratic convergence from a ~1e-2 offset).
ROBOT_NIK_PROJECT_MAXITER = 30
# Singular values below this fraction of the largest count as zero: Jacobian rank (can the robot
# orient its end effector? is it redundant?) and pseudo-inverses. Over 200 random configurations of
# each example robot the smallest kept ratio sigma_k / sigma_max was 9e-5 (UR5e near a wrist
# singularity), the 1st percentile > 1e-3; rounding gives ~1e-16.
ROBOT_NIK_RANK_RTOL = 1e-9
# Configurations (seeded, within limits) at which the generic Jacobian rank is taken: the rank
# there is the largest over a few random points, so a singular sample cannot understate it.
ROBOT_NIK_RANK_SAMPLES = 6
# A target quaternion may be off unit norm by this (YAML values typed with 4 digits, 0.7071, are off by
# ~1e-5); beyond it the four numbers are a typo, not rounding, and are refused instead of normalised.
ROBOT_QUAT_NORM_TOL = 1e-3
# Gauss-Legendre points per trajectory time interval for the integrals (11), (39)-(41): u0 is smooth
# inside an interval (q is a cubic), 4 points integrate degree-7 polynomials exactly; C* changes by
# 2.7e-6 relative from 4 to 16 points on the paper example at N_t = 20 (w'' jumps at spring nodes).
TRAJ_GAUSS_POINTS = 4
# Mean |u| (Table 2) has kinks where u changes sign, so Gauss quadrature converges only as h^2: it is
# evaluated on a report grid of at least TRAJ_REPORT_MIN_INTERVALS subintervals (each trajectory
# interval split evenly) with TRAJ_REPORT_GAUSS_POINTS points each. On the paper example the fitted
# masses change by < 2e-5 relative between 400 and 800 subintervals (tests/trajectory).
TRAJ_REPORT_MIN_INTERVALS = 400
TRAJ_REPORT_GAUSS_POINTS = 8
# Default number of trajectory time intervals N_t on [0, T] (Section 3, (30)); T = 20 s and the Table 1
# window edges are integers, so N_t must be a multiple of 20 for exact window constraints.
TRAJ_DEFAULT_NT = 40
# Default number of spring intervals N per joint (Section 3, (15)); the paper's Note 3: N < 8.
TRAJ_DEFAULT_SPRING_N = 6
# Outer SQP (scipy SLSQP) on C*(X): stop when the relative cost change is below this, or after the cap.
TRAJ_SQP_FTOL = 1e-10
TRAJ_SQP_MAXITER = 300
# Outer solver by default: "newton" (exact Hessian, trajectory/sqp.py) or "slsqp" (scipy, dense BFGS; the
# reference the Newton path is tested against).
TRAJ_OUTER_METHOD = "newton"
# Forward-difference step (relative, times max(1, |x|) [rad, rad/s]) of the second derivatives of u0 in the Newton
# Hessian of C*(X) (trajectory/cost.py): the error is O(h) + O(eps/h), ~1e-7 relative; the Hessian is only the
# model of the Newton step (the gradient is exact), so this slows the last iterations from quadratic to a
# linear rate of ~1e-7 and leaves the optimum where it is.
TRAJ_HESSIAN_FD_STEP = 1e-7
# Multi-start on the Newton path (trajectory/optimize.multistart): a start after the first is abandoned once,
# after at least TRAJ_GIVE_UP_MIN_ITER iterations, TRAJ_GIVE_UP_FACTOR times its average decrease over the last
# TRAJ_GIVE_UP_WINDOW iterations, kept up for every iteration left, would still end above the best start's cost
# so far: it crawls in a worse basin. On the paper arm the no-spring design from the linear design's optimum
# crawled at ~3e-3 per iteration 12 % above the best start and ran into the 300-iteration cap: half the stage's
# time, for a start that could not win. A start that is converging (a Newton method's decrease grows or
# collapses to the optimum) is never cut by this: only its rate matters, against the distance to the best.
TRAJ_GIVE_UP_MIN_ITER = 20
TRAJ_GIVE_UP_WINDOW = 10
TRAJ_GIVE_UP_FACTOR = 10.0
# Newton SQP on C*(X) (trajectory/sqp.py). Levenberg-Marquardt weight mu, relative to the largest diagonal entry
# of the Hessian: it starts small (the exact Hessian is usually a good model), shrinks on good steps and grows on
# poor ones; beyond MU_MAX the step is below rounding and the solver stops.
TRAJ_NEWTON_MU_INIT = 1e2
TRAJ_NEWTON_MU_MAX = 1e10
# A Hessian is reused for the next step when the last one's actual/predicted decrease was at least this: each
# exact Hessian costs 2n + 1 RNEA-derivative passes over the samples, and a model that predicted the last step
# this well is still a good model one step on.
TRAJ_NEWTON_REUSE_RHO = 0.9
# Active-set QP subproblem: a step or a multiplier counts as zero below this (relative, data are O(1) rad); the
# working set may change this many times in one QP (each change adds or drops one row of (3): the paper arm's
# no-spring optimum has ~40 active rows at N_t = 40).
TRAJ_NEWTON_QP_TOL = 1e-12
# An equality-constrained QP step counts as zero below this times the step sizes (|B^-1 g| + |d|): the solve's
# rounding (eps times the condition of the working-set Schur complement, ~1e-12 of them on the paper arm) must
# not be taken as a direction, or the working set cycles through rows at zero step length.
TRAJ_NEWTON_QP_STEP_RTOL = 1e-9
TRAJ_NEWTON_QP_MAX_CHANGES = 5000
# Window-edge alignment: a window edge t is a node time if |t/Δt - round(t/Δt)| is below this.
TRAJ_NODE_ALIGN_TOL = 1e-9
# Points of the q grid on which spring profiles w_i(q) and stiffness are reported (plots, Figs. 5-7).
TRAJ_PROFILE_POINTS = 201

# --- spool (spool/) -----------------------------------------------------------------------------
# Default number of spool angles the outline is synthesised at (uniform in phi). The polygon's torque
# error is O(h^2); 721 points give 1.5e-6 of peak |w| on the tests' sign-changing pair (4 rad of spool).
SPOOL_DEFAULT_N_PHI = 721
# The closing hub of the outline is a circle of this fraction of the smallest moment arm: strictly
# inside every cable line, so it never touches the cable, and it puts the axis O inside the part.
SPOOL_HUB_RADIUS_FRACTION = 0.5
# Points on the closing hub circle (only its part on the convex hull is kept).
SPOOL_HUB_N_POINTS = 181
# The outline's normal may sweep at most 2*pi minus this [rad]; beyond, the cable wraps over itself.
SPOOL_MAX_SWEEP_MARGIN = 0.05
# The outline must stay inside a circle of (1 - this) * d, so the anchor A stays clear of the spool.
SPOOL_ANCHOR_CLEARANCE = 0.05
# A cable line is a supporting line if no outline point lies beyond it by more than this times the
# largest radius; exact envelope points of a convex arc lie inside to rounding (~1e-16).
SPOOL_SUPPORT_REL_TOL = 1e-9
# Convexity: radius of curvature must exceed this times the largest radius (a flat spot is not a wrap).
SPOOL_CURVATURE_REL_TOL = 1e-9
# Polygon convexity check of the forward model: edge cross products below -tol * R^2 are concave.
SPOOL_POLY_CONVEX_REL_TOL = 1e-9
# Central-difference step [rad] of the energy cross-check torque = dE/dphi. The polygon's L(phi) is
# C^1 with curvature jumps at vertex switches, so the error is O(h * jump); 1e-6 rad gives < 1e-6 rel.
SPOOL_ENERGY_FD_STEP = 1e-6
# Vertices processed per block in the forward tangent search (memory bound, not accuracy).
SPOOL_FORWARD_BLOCK = 256
# Stiffness-for-radius search: log-spaced scan of k_s over [1e-3, 1e4] * F_0^2 / (2 W_end) with this
# many points, then Brent on log k_s to this relative tolerance and iteration cap.
SPOOL_STIFFNESS_SCAN_N = 57
SPOOL_STIFFNESS_SCAN_LO = 1e-3
SPOOL_STIFFNESS_SCAN_HI = 1e4
SPOOL_STIFFNESS_RTOL = 1e-10
SPOOL_STIFFNESS_MAXITER = 200

# --- dynamics (dynamics/) ----------------------------------------------------------------------
# solve_ivp tolerances of every actuator/knee simulation. The states are O(1) rad (and O(10) rad/s),
# so rtol 1e-8 with atol 1e-10 keeps step-response errors ~1e-8 of the closed forms after (9), (14).
DYN_IVP_RTOL = 1e-8
DYN_IVP_ATOL = 1e-10
# Tighter pair for the energy-conservation check (beta = 0, fixed slider, DOP853).
DYN_ENERGY_RTOL = 1e-11
DYN_ENERGY_ATOL = 1e-12
# Default number of stored output samples of a step response or knee task.
DYN_N_SAMPLES = 801
# Spectral-abscissa bisection for the SEA free bound (15): relative tolerance on k_d and iteration cap.
DYN_SEA_KD_RTOL = 1e-12
DYN_SEA_MAXITER = 200
# The bracket [k_lo, k_hi] for k_d is grown by factors of 2 at most this many times.
DYN_SEA_BRACKET_MAX_DOUBLINGS = 80
# Lowest bracket end as a fraction of the scale k0 + alpha*beta + alpha^2 (must be strictly stable).
DYN_SEA_KD_LO_FRACTION = 1e-6
# Positive-realness scan of the SEA port impedance: omega log-grid from lo to hi times the scale
# max(alpha, beta, sqrt(k0)), n points, then a bounded Brent refinement in log(omega); the omega -> 0
# limit is evaluated exactly from A^-1 and A^-2 (it is where (16) is decided). The grid starts at
# 1e-2: below, Re Z is computed from |Z| ~ k_d/omega with cancellation error ~ eps*cond*k_d/omega.
DYN_PR_OMEGA_LO = 1e-2
DYN_PR_OMEGA_HI = 1e4
DYN_PR_OMEGA_N = 401
DYN_PR_XATOL = 1e-10
# Equilibrium search on a torque map: sign changes on this many q points, then Brent to this xtol [rad].
DYN_EQ_SCAN_N = 401
DYN_EQ_XTOL = 1e-12
# Stiffness estimate M/q of the stance task is flagged invalid where |q| is below this [rad].
DYN_STIFFNESS_MIN_ANGLE = 1e-6
# The swing task says the knee "left the origin" when q exceeds this flexion [rad] (about 2.9 deg);
# the same threshold crossed downwards marks the return, so the hysteresis is threshold-consistent.
DYN_SWING_LEAVE_ANGLE = 0.05
# Joint stop (knee tasks): a rebound slower than this ends in rest against the stop [rad/s]; more
# impacts than the cap in one task means chattering the model cannot resolve (NumericsError); while
# resting, the integrator's step is at most this fraction of the slider segment, so a release (net
# torque turning positive) inside a segment is not stepped over.
DYN_STOP_REST_SPEED = 1e-6
# A flight that starts on the stop at rest (a release, a touch with the net moment pulling away) has
# lifted off once q > q_stop + this [rad]; until then only q < q_stop - this counts as an impact, so
# the integrator's error below q_stop is not a new impact. 100 x DYN_IVP_ATOL: events are only
# checked at step ends, and a PNSA with no load moment at q = 0 hovers there (f_a(0, q_m) = 0).
DYN_STOP_CONTACT_SLOP = 1e-8
DYN_STOP_MAX_IMPACTS = 1000
DYN_STOP_REST_MAX_STEP_FRACTION = 1.0 / 200.0

# --- mechanisms (exact large-deflection models: leaf_spring, cam, composite, equilibria, calibration) ---
# Fixed-step RK4 steps along the active leaf of the shooting integrator (integrator='rk4', the independent
# check of the closed form); the discretisation error of the tip state is ~1e-10 relative at 96 steps for
# |theta| < 1.5 rad (checked against the closed form and DOP853 in tests).
MECH_LEAF_RK4_STEPS = 96
# Closed-form elastica (mechanisms/elastica.py). Complex-step size of its Jacobian: any h << 1 gives the
# derivative to rounding (nothing is subtracted); at 1e-30 the values carry an h^2 ~ 1e-60 and nothing underflows.
ELASTICA_COMPLEX_STEP = 1e-30
# Below this elliptic parameter dD/dm = (I - D)/(2m) would lose eps/m; a complex step through R_D is used.
ELASTICA_SMALL_M = 1e-2
# Force-free corner: where P l^2 (dimensionless force times length^2) is below this, the Taylor series of
# the initial-value problem replaces the elliptic form, whose force frame is undefined at P = 0 (its
# Jacobian in fx, fy loses ~eps / (P l^2) there: 2e-12 at this value, see test_elastica).
ELASTICA_SERIES_PL2 = 1e-4
# The series is summed over steps of bend |m0| h at most this [rad], with this many terms: its terms fall
# like n^2 (|m0| h)^n / n! (the force response carries the n^2), 2e-20 at 2 rad and n = 32; DOP853 agrees
# to 7e-14 up to 14 rad of bending (test_elastica).
ELASTICA_SERIES_MAX_BEND = 2.0
ELASTICA_SERIES_ORDER = 32
# Newton on the 4 dimensionless shooting residuals (moment, x, y at B; axial balance (21)):
# converged when the max-norm residual is below this (residuals are lengths / L0 and forces L0^2/EI).
MECH_LEAF_NEWTON_TOL = 1e-11
MECH_LEAF_NEWTON_MAXITER = 30
# Forward-difference step of the Newton Jacobian in the dimensionless unknowns (RK4 shooting only; the
# closed form's Jacobian is exact).
MECH_LEAF_JAC_STEP = 1e-7
# Largest Newton update of any dimensionless unknown per iteration (damps wild first steps).
MECH_LEAF_MAX_STEP = 0.5
# Continuation along q: the march's nodes along |q| are at most this far apart [rad] (the RK4 continuation's
# largest substep); with the cubic predictor the first Newton correction stays below 1e-3 on the paper
# designs, so a node takes two iterations.
MECH_CONT_MAX_DQ = 0.05
# The march's nodes are MECH_CONT_MAX_DQ apart; every grid point then starts Newton from their cubic
# Hermite interpolant (error ~ h^4 |u''''| / 384 ~ 2e-8 |u''''|, so one or two iterations). A point whose
# Newton fails there is reached by continuation from its node in this many substeps instead.
MECH_CONT_FALLBACK_SUBSTEPS = 4
# A march node's Newton stops once its step is below this: Newton's quadratic convergence leaves it ~1e-10
# from the solution, far below the 1e-5..1e-8 error of the predictors it feeds (the grid points themselves
# are converged to MECH_LEAF_NEWTON_TOL in the batch).
MECH_CONT_NODE_STEP = 1e-5
# Slider positions beyond this leave too little active leaf for the solver (L -> 0 as q_m -> 1).
MECH_QM_MAX = 0.95
# Equilibrium search: Brent xtol on q [rad] and on q_m (root of k_a(0, q_m)).
MECH_EQ_XTOL = 1e-10
MECH_QM0_XTOL = 1e-10
# Calibration: least-squares tolerances and the coarse grids used inside the exact-model loop.
MECH_CAL_FTOL = 1e-10
MECH_CAL_XTOL = 1e-10
MECH_CAL_MAX_NFEV = 200
MECH_CAL_N_Q = 41
# Deflection range end [rad] of that search (and the value reported when the joint runs past it): 1.5 x the
# mechanism stage's default 1 rad range, beyond Fig. 8's 60 deg.
MECH_CAL_Q_END = 1.5

# --- sweep (sweep/) ----------------------------------------------------------------------------
# Largest number of points one sweep may have (the product of its group sizes): each point is a
# run folder of its own, so a typo such as 1:2:10000 x 1:2:10000 is refused before anything runs.
SWEEP_MAX_POINTS = 10_000
# Range values start + (stop - start) i / (count - 1) are rounded to this many significant digits,
# so 0.02:0.06:3 gives 0.04, not 0.039999999999999994: the same design from a list or a range has
# the same spec hash and cache key. 15 digits changes a value by < 5e-16 relative (below a double's
# spacing for most values), far below any physical tolerance.
SWEEP_VALUE_SIG_DIGITS = 15
# sweep.parquet and sweep.json's counts are rewritten at most once per this many seconds while points
# complete (and always at the end or on interruption), so a long sweep can be inspected without O(N^2)
# rewriting; each point's own record (its points.jsonl line or its run folder) is written as it finishes.
SWEEP_TABLE_FLUSH_S = 1.0
# Seconds to wait for a Dask scheduler to answer before the sweep fails with a one-line error.
SWEEP_DASK_CONNECT_TIMEOUT_S = 30
# BLAS threads per process-pool worker: the sweep's parallelism is its points. OpenBLAS's default
# (one spinning thread per core in every worker) oversubscribes the cores: measured on 2 cores, 4
# analytic points took 10.9 s on 2 workers vs 10.5 s in-process; with 1 thread, 4.0 s vs 7.8 s
# (one moment of a shared, loaded machine; later runs there varied by 2x either way).
# (Dask's nanny already starts its worker processes with OPENBLAS/OMP/MKL_NUM_THREADS=1.)
SWEEP_WORKER_BLAS_THREADS = 1

# --- dynamics stage (stages/dynamics.py) ---
# Initial output angle of the PNSA slider step [rad]: a small offset from the origin, the 'design
# imperfection' of Section III, so the joint can leave the origin once it turns unstable.
DYN_PNSA_STEP_Q0 = 1e-3

# --- emulation (emulation/: PNSA as a programmable nonlinear spring) ---------------------------
# Initial uniform grid of the slider schedule q_m(q_j) over the joint range; the table is then
# refined where it misses EMU_INTERP_* (below), so this only sets the coarsest spacing. 33 points over
# ~1 rad of joint travel put 2-3 nodes per spline cell of the mechanism's 121-point q grid.
EMU_SCHEDULE_POINTS = 33
# Slider positions scanned on the spline map per schedule node to find every root of
# tau_j(q, q_m) = w(q) and the band edges: 0.005 of travel on [0, 0.9], far below the spline's q_m
# spacing (0.09), so two roots closer than this would also be closer than the map resolves.
EMU_QM_SCAN_N = 181
# Safeguarded Newton on q_m for the exact root: stop when |tau - w| is below this times the map's
# torque scale (the leaf solver converges its residuals to 1e-11, so 1e-10 is attainable and far
# below the 1e-6 the schedule promises), or the bracket is below EMU_ROOT_QM_XTOL.
EMU_ROOT_TORQUE_RTOL = 1e-10
EMU_ROOT_QM_XTOL = 1e-13
EMU_ROOT_MAXITER = 60
# The exact root is sought in the spline's sign-change cell widened by this many scan cells on each
# side: the spline's q_m error on the 11-point mechanism grid is ~1e-4, well inside one cell (0.005).
EMU_ROOT_BRACKET_CELLS = 2
# Schedule table accuracy, checked at every interval's midpoint against a direct exact solve there:
# torque of the interpolated table within EMU_INTERP_RTOL of the joint torque scale (the promised
# 1e-6 with a 10x margin for points other than midpoints), and slider position within
# EMU_INTERP_QM_ATOL (7.7 um of slider travel for L0 = 77 mm; it sets the slider-speed accuracy).
EMU_INTERP_RTOL = 1e-7
EMU_INTERP_QM_ATOL = 1e-4
# Rounds of midpoint insertion; an interval still failing after them (1/256 of the initial spacing)
# is flagged unresolved: a branch jump (q_m discontinuous) or a fold (dq_m/dq -> infinity).
EMU_REFINE_MAX_ROUNDS = 8
# Brent tolerance [rad of joint angle] on the point where the root reaches a slider bound (a kink
# node of the table: one-sided slopes). Far below any grid spacing.
EMU_KINK_XTOL = 1e-12
# Softplus sharpness of the positive part of the slider power in the programmable-spring cost:
# beta = this / P_ref with P_ref the peak |slider power| of the starting schedule. The smoothed energy
# exceeds the exact positive part by at most T log(2) / (beta eta), i.e. 0.7 % of T P_ref / eta.
EMU_SOFTPLUS_SHARPNESS = 100.0
# Default periodic Hermite intervals of the programmable slider correction over one period T.
EMU_PROGRAM_INTERVALS = 40
# SLSQP on the programmable-spring cost (normalised by its starting value): stop when it changes by
# less than this between iterations, or at the cap (per constraint round). Measured on the paper arm's
# yaw joint (800 samples, N_t = 40): 1e-6 ends within 1e-4 relative of a 1e-8 solve in 1/5 of the time
# (3.7 s vs 17 s); the comparisons the stage reports are not finer than that.
EMU_SQP_FTOL = 1e-6
EMU_SQP_MAXITER = 200
# A node whose PNSA angle is within this of the origin [rad] is solved at the origin, where f_a does
# not depend on q_m (C.6) and the slider matches the stiffness instead: the root condition degenerates
# as |q| -> 0 (df_a/dq_m ~ q), and the limit differs from the value at 1e-6 rad by ~1e-6 in q_m,
# below EMU_INTERP_QM_ATOL. The expansion's w'' uses a central difference of w' with this step [rad].
EMU_ORIGIN_ATOL = 1e-6
EMU_ORIGIN_FD_STEP = 1e-4
# A root where |n_t df_a/dq_m| is below this times the torque scale (per unit q_m) gets a secant slope
# from its neighbours instead of the implicit-function one, whose 0/0 is rounding there (two root
# branches crossing); 1e-6 is ~1e4 above the 1e-10 root tolerance, so the implicit slope's error from
# the root tolerance alone stays below 1e-4 wherever it is used.
EMU_SLOPE_FQM_RTOL = 1e-6
# Constraint generation for the slider bounds of the programmable law: the first SLSQP solve holds the
# samples whose starting q_m is within this fraction of the slider range of a bound, plus this many
# evenly spread samples per Hermite interval; violated samples (beyond EMU_BOUND_ATOL, far above
# SLSQP's feasibility error on linear rows) and those the solution brings within the margin are
# added, for at most this many solves. Measured on the paper arm's yaw joint (800 samples): 34 ms per SLSQP iteration with all
# 1600 rows.
EMU_BOUND_MARGIN = 0.05
EMU_BOUND_ROWS_PER_INTERVAL = 4
EMU_BOUND_ATOL = 1e-9
# The optimum counts as within its bounds (success) up to this excess: SLSQP meets its active rows only to
# its own feasibility accuracy (measured: 6.6e-7 of q_m on the paper arm's shoulder with 3200 samples, a
# law resting near q_m = 0). Relative to 1 for q_m (0.08 um of slider for L0 = 77 mm), to the bound for
# the speed. The returned law is clipped to the slider range either way.
EMU_BOUND_FEAS_TOL = 1e-6
EMU_BOUND_ROUNDS = 6
# Emulation stage's exact-torque check (issue 15): at this many random samples per slider law, and as
# many random joint angles between the schedule table's reachable nodes, fresh exact solves (no warm
# start) must agree with the reported torque, and with w, to this fraction of the joint torque scale.
# The table promises EMU_INTERP_RTOL (1e-7) at its interval midpoints; 1e-6 leaves room for the points
# between them.
EMU_EXACT_CHECK_POINTS = 24
EMU_EXACT_CHECK_RTOL = 1e-6
# The emulation's spline map spans the PNSA angles the task reaches, widened by this fraction of their
# span on each side (the schedule's root scan needs the map to contain every angle it is asked about).
EMU_MAP_MARGIN = 0.02
# A slider limit (limits.slider_speed, ...) counts as met up to this relative excess: the programmable
# law is optimised onto the speed bound, which SLSQP meets to its feasibility tolerance (~1e-9).
EMU_LIMIT_RTOL = 1e-6

# --- spool parts, solids and manufacturing checks (spool/part.py, solid.py, manufacture.py) -----
# Polygon points of the bore (and the anchor pocket) used by the wall-thickness check: the chord of a
# 5 mm bore at 256 points sags 0.2 um, far below any wall a machinist would check.
PART_BORE_N_POINTS = 256
# Largest distance of a spool solid's groove bottom from the pitch curve offset by the cable radius (issue 26:
# what a good FDM print or a finishing pass holds, 0.05 mm; the solids measure ~1e-7 m)
PART_SECTION_TOL = 5e-5
# Polygon points of the cam plate's rim from (24) (its solid is an exact circle; this is for checks).
PART_CAM_N_POINTS = 720
# Turning angles between consecutive edges of a pitch curve below -this [rad] count as concave: a
# synthesised convex arc turns by ~1e-3 rad per edge, rounding of the points gives ~1e-13.
MANUFACTURE_CONVEX_TURN_TOL = 1e-9
# Cutting tools (bore, anchor pocket, hub) start and end this far [m] beyond the faces they open in,
# so no boolean works on coincident faces (OpenCascade's weakest case); 0.1 mm is far above 1e-7 mm.
SOLID_OVERCUT = 1e-4
# Angular deflection [rad] of the solids' meshes: with the linear one it bounds the facets on small arcs
# (the bore, the pocket); 0.2 rad keeps a 5 mm bore at ~32 facets.
SOLID_ANGULAR_DEFLECTION = 0.2
# Mesh nodes closer than this times the linear deflection are one node (edge nodes two faces share
# agree to ~1e-12 mm; distinct nodes sit at least ~the deflection apart).
SOLID_MERGE_REL_TOL = 1e-6
# The solids' B-spline through the offset arc stays within this [m] of every offset point (OCCT's
# PointsToBSpline): 0.1 um, 500 times below the 0.05 mm a section of the part is checked to.
SOLID_SPLINE_TOL = 1e-7
# Edges per block of the self-intersection test's pairwise arrays (memory bound, not accuracy).
MANUFACTURE_SEGMENT_BLOCK = 256

# ---------------------------------------------------------------------------------------------- drives (robot/drivetrain.py)
# A joint slower than this [rad/s or m/s] is at rest: its gearbox holds the load (driving, 1/eta), whatever the sign of
# the creep a simulated rest has (measured: MuJoCo's pendulum held by a soft PD loop creeps at 1e-7 rad/s; counted
# back-driven (eta) it moved the holding design's energy per cycle by 2 %). 1e-4 rad/s is 0.006 deg/s, far below any
# motion a gearbox transmits as motion rather than holds through its stiction
DRIVE_HOLD_SPEED = 1e-4

# pnsa optimize (pnsa_cli/sweep/study.py): the fewest feasible trials over which parameter importances are computed
# (PED-ANOVA compares the best tenth of the trials with all of them: fewer than ten leave it one trial to judge)
STUDY_IMPORTANCE_MIN_TRIALS = 10
