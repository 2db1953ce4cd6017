"""Every solver tolerance, iteration cap and default grid size used by the numerics, named, in one place.

Each section belongs to one numeric package; the constant's comment says what it bounds and why
the value is enough. Grid sizes here are defaults; a spec may override the ones it exposes.
"""

# --- analytic PNSA model (mechanisms/closed_form.py) -------------------------------------------
# Relative step of the central differences the analytic stage uses to cross-check closed forms.
ANALYTIC_FD_REL_STEP = 1e-4
# Brent root tolerance on q_m when the stiffness zero crossing is located numerically.
ANALYTIC_ROOT_XTOL = 1e-12
