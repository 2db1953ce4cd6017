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
# rejected: a range computed as min/max of the samples may miss them by a rounding error.
HERMITE_RANGE_REL_TOL = 1e-12

# --- robot and trajectory (robot/, trajectory/) ------------------------------------------------
# Geometry checks of the yaw-pitch-pitch arm read from a URDF [m]: URDF numbers are printed with
# 9 significant digits, so 1e-9 m is far above rounding and far below any real misalignment.
ROBOT_GEOMETRY_TOL = 1e-9
# FK(IK(p)) must return p to this distance [m]; the closed form is exact to ~1e-15 m.
ROBOT_IK_FK_TOL = 1e-9
# Gauss-Legendre points per trajectory time interval for the integrals (11), (39)-(41): u0 is smooth
# inside an interval (q is a cubic), 4 points integrate degree-7 polynomials exactly; C changes by
# < 1e-6 relative between 4 and 8 points on the paper example (tests/trajectory).
TRAJ_GAUSS_POINTS = 4
# Gauss-Legendre points per interval for mean |u| (Table 2): |u| has kinks where u changes sign, so it
# converges only algebraically; 16 points give 4 significant digits on the paper example.
TRAJ_ABS_GAUSS_POINTS = 16
# Default number of trajectory time intervals N_t on [0, T] (Section 3, (30)); T = 20 s and the Table 1
# window edges are integers, so N_t must be a multiple of 20 for exact window constraints.
TRAJ_DEFAULT_NT = 40
# Default number of spring intervals N per joint (Section 3, (15)); the paper's Note 3: N < 8.
TRAJ_DEFAULT_SPRING_N = 6
# Curvature weights lambda_i (61): "nonlinear" design uses the paper's Fig. 6 value 0.2; the "linear"
# design uses a lambda large enough that max |w''| Δq^2 / max |w| < 1e-3 on the paper example.
TRAJ_LAMBDA_NONLINEAR = 0.2
TRAJ_LAMBDA_LINEAR = 1e5
# Outer SQP (scipy SLSQP) on C*(X): stop when the relative cost change is below this, or after the cap.
TRAJ_SQP_FTOL = 1e-10
TRAJ_SQP_MAXITER = 300
# Window-edge alignment: a window edge t is a node time if |t/Δt - round(t/Δt)| is below this.
TRAJ_NODE_ALIGN_TOL = 1e-9
# Minimum stiffness of the Fig. 7 constrained spring at p1-p4 [N m/rad].
TRAJ_FIG7_MIN_STIFFNESS = 0.05
