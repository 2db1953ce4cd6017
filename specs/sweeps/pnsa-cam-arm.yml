# Sweep of the Braun 2018 PNSA over the cam spring rate k_c and the lever arm a = OA (21 points):
#   pnsa sweep specs/sweeps/pnsa-analytic.yaml --sweep-file specs/sweeps/pnsa-cam-arm.yml
# Question: which cam spring and lever arm give the deepest negative stiffness at q_m = 0 while the
# mode switch q_m0 stays above 0.5 (the paper reports equilibrium control for q_m in [0, 0.6])?
# (A sweep file, not a spec: keys name, description, grid, best, where.)
name: pnsa-cam-arm
description: cam spring rate x lever arm, analytic model
grid:
  - actuator.cam.k_c: 15000:30000:7        # N/m, the paper's 21900 lies inside
  - actuator.a: [0.024, 0.0286, 0.034]     # m, the spec's 0.0286 and +-20 %
best: k_total_min=min
where: "q_m0_analytic > 0.5"
