"""Datasheet of an exact PNSA design in the spirit of Grioli et al. (IJRR 2015).

Braun, Chalvet & Dahiya 2018, Sections IV-V: stiffness range at the origin (C.5), torque-deflection at
several slider settings (Fig. 5(c), 6(c)), passive deflection range, maximum torque, motor force to hold a
deflection and to change stiffness at q = 0 (zero by C.6), and the bifurcation point (C.3).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from pnsa_cli.errors import NumericsError
from pnsa_cli.mechanisms import closed_form as cf
from pnsa_cli.mechanisms.cam import cam_state
from pnsa_cli.mechanisms.closed_form import CamParams, LeafParams
from pnsa_cli.mechanisms.composite import CompositeModel
from pnsa_cli.mechanisms.equilibria import equilibria, q_m0_exact


@dataclass(frozen=True)
class Datasheet:
    """All SI. q_m_grid (n_qm,), k_origin [Nm/rad] exact k_a(0, q_m) on it; k_origin_min/max; q_m_settings
    (n_s,), q (n_q,), torque [Nm] f_a (n_s, n_q), hold_force [N] F_m (n_s, n_q); deflection_range [rad]
    (min, max) where every setting converged; max_torque [Nm] max |f_a|; max_hold_force [N];
    change_force_at_origin [N] F_m at q = 0 over q_m_grid (C.6, zero); motor_force_at_origin_max [N];
    q_m0_exact / q_m0_analytic [1] (None when absent); k_II1 [Nm/rad] (27); k_total_min [Nm/rad] exact
    k_a(0, 0); q_eq_max [rad] largest |q| of a stable equilibrium over the slider grid (of `equilibria_set`: with
    the joint's stop at q = 0 or without; unilateral when none is given);
    slope_error_positive: max over q_m_grid of |exact k_I(0, q_m) / (23) - 1|; slope_error_negative:
    |exact k_II(0) / (27) - 1|."""

    q_m_grid: np.ndarray
    k_origin: np.ndarray
    k_origin_min: float
    k_origin_max: float
    q_m_settings: np.ndarray
    q: np.ndarray
    torque: np.ndarray
    hold_force: np.ndarray
    deflection_range: tuple
    max_torque: float
    max_hold_force: float
    change_force_at_origin: np.ndarray
    motor_force_at_origin_max: float
    q_m0_exact: float | None
    q_m0_analytic: float | None
    k_II1: float
    k_total_min: float
    q_eq_max: float
    slope_error_positive: float
    slope_error_negative: float


def datasheet(p: LeafParams, c: CamParams, *, q_m_max: float, settings, q_max: float, n_q: int, n_qm: int,
              progress: Callable[[int, int], None] | None = None,
              model: CompositeModel | None = None, equilibria_set=None) -> Datasheet:
    """Datasheet of the exact model on q in [-q_max, q_max] and q_m in [0, q_m_max].

    model: the composite model to describe (with its imperfection torque and F_e reading); default the
    plain CompositeModel(p, c). equilibria_set: the EquilibriumSet of the same model as the joint has it (with a
    stop at q = 0 or without), when the caller has already solved it (the largest stable deflection, and the
    bifurcation point when it covers the same slider range, are then read from it, not re-solved); without it,
    the equilibria of a unilateral joint are solved here.
    """
    model = CompositeModel(p, c) if model is None else model
    g = np.linspace(0.0, q_m_max, n_qm)
    k0 = np.asarray(model.k_a_origin(g), dtype=float)
    s = np.asarray(settings, dtype=float)
    q = np.linspace(-q_max, q_max, n_q)
    fam = model.family(q, s, progress=progress)
    ok_cols = np.all(fam.converged, axis=0)
    if not np.any(ok_cols):
        raise NumericsError("leaf elastica converged at no deflection of the datasheet grid")
    origin = model.leaf.solve_points(np.zeros_like(g), g)
    try:
        qa = float(cf.q_m0(p, c))
    except NumericsError:
        qa = None
    es = equilibria_set if equilibria_set is not None else equilibria(model, g, q_max=q_max, n_q=max(21, n_q // 2), unilateral=True)
    k_I_exact0 = origin.k_I
    # the given equilibria located the same root of k_a(0, q_m) when they cover the same slider range
    same_range = equilibria_set is not None and float(np.max(equilibria_set.q_m_grid)) == q_m_max
    qm0 = equilibria_set.q_m0_exact if same_range else q_m0_exact(model, q_m_max=q_m_max)
    return Datasheet(
        q_m_grid=g, k_origin=k0, k_origin_min=float(k0.min()), k_origin_max=float(k0.max()), q_m_settings=s,
        q=q, torque=fam.f_a, hold_force=fam.F_m, deflection_range=(float(q[ok_cols].min()), float(q[ok_cols].max())),
        max_torque=float(np.nanmax(np.abs(fam.f_a))), max_hold_force=float(np.nanmax(fam.F_m)),
        change_force_at_origin=np.asarray(origin.F_m, dtype=float),
        motor_force_at_origin_max=float(np.max(np.abs(origin.F_m))), q_m0_exact=qm0, q_m0_analytic=qa,
        k_II1=float(cf.k_II1(c)), k_total_min=float(k0[0]), q_eq_max=es.q_eq_max,
        slope_error_positive=float(np.max(np.abs(k_I_exact0 / cf.k_I1(g, p) - 1.0))),
        slope_error_negative=float(abs(float(cam_state(0.0, c).k_II) / cf.k_II1(c) - 1.0)),
    )
