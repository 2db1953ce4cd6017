"""What the trajectory tests share: the paper arm's Table 1 problem at reduced resolution."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pnsa_cli.trajectory.hermite_traj import Parameterization, StopWindow, TimeGrid, parameterize, time_grid
from pnsa_cli.trajectory.initial import initial_trajectory
from pnsa_cli.trajectory.paper_example import fit_schmit_arm, schmit_robot, table1_windows


@dataclass(frozen=True)
class ArmProblem:
    """The fitted paper arm, its Table 1 windows, a time grid (T = 20 s), the initial trajectory X0, its
    parameterisation and X: X0 moved by a random admissible perturbation (the windows and ranges kept)."""

    robot: object
    windows: list[StopWindow]
    grid: TimeGrid
    X0: np.ndarray
    par: Parameterization
    X: np.ndarray


def arm_problem(seed: int, n_t: int = 20, n_gauss: int = 4, scale: float = 0.05) -> ArmProblem:
    robot = schmit_robot(fit_schmit_arm().params)
    W = table1_windows(robot)
    g = time_grid(20.0, n_t, n_gauss)
    X0 = initial_trajectory(W, g)
    par = parameterize(3, g, W)
    z = par.z_of(X0) + scale * np.random.default_rng(seed).standard_normal(par.n_free)
    return ArmProblem(robot, W, g, X0, par, par.X_of(z))
