"""Negative-stiffness mechanism: eccentric circular cam on the output shaft pressing a spring-loaded roller.

Braun, Chalvet & Dahiya 2018, Section IV-B, (24)-(27). Reading established here (see
docs/paper-notes.md (exact mechanism models), "Cam"):

* (24) rho = R/8 [5 cos(theta - q) + sqrt(64 - 25 sin^2(theta - q))] is the polar equation of a circle
  of radius R whose centre sits at distance d = 5R/8 from the rotation axis, in the direction theta = q
  (largest radius 13R/8 at theta = q, smallest 3R/8 opposite). At q = 0 the roller sits on the peak.
* The roller (radius r) centre moves on the line theta = 0 at distance c(q) from the axis; it touches the
  circle, so |roller centre - cam centre| = R + r and c(q) = d cos q + sqrt((R + r)^2 - d^2 sin^2 q).
* "c(q) represents the compression of the spring": the spring energy is V = k_c c(q)^2 / 2 (free length
  reaching the axis). This is the only preload under which the slope at 0 equals (27).
* The printed contact equations (25) cannot be solved at q = 0 (third line gives theta_2 = pi/2, first
  gives theta_2 = 0); the consistent form, with theta_2 the angle of the contact normal at the roller
  measured from the line of centres, is
      rho(theta_1) sin theta_1 - r sin theta_2 = 0,
      rho(theta_1) cos theta_1 + r cos theta_2 - c = 0,
      s(theta_1) tan theta_2 - 1 = 0.
* Torque on the output: f_II = -dV/dq = k_c c^2 tan theta_2 (force balance of the roller on its guide
  gives the same). The printed moment (1/2) k_c c^2 sin(2 theta_2) agrees only to first order in q;
  its cubic coefficient is the printed (26), while the energy-consistent cubic is `k_II3_energy`.

Sign convention as in closed_form: f_II(q) ~ -k_II1 q + k_II3 q^3, k_II1 < 0 (destabilising).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import root

from pnsa_cli.errors import NumericsError
from pnsa_cli.mechanisms.closed_form import CamParams


@dataclass(frozen=True)
class CamState:
    """Exact cam state at each output angle q [rad] (arrays of the shape of q).

    c [m]: roller-centre distance from the axis = spring compression; theta_1 [rad]: polar angle of the
    contact point in the fixed frame (from the line of centres); theta_2 [rad]: contact-normal angle at
    the roller; f_II [Nm]: energy-consistent torque -dV/dq; f_II_printed [Nm]: the printed moment
    (1/2) k_c c^2 sin 2 theta_2; k_II [Nm/rad]: stiffness -df_II/dq; V [J]: spring energy k_c c^2 / 2.
    """

    q: np.ndarray
    c: np.ndarray
    theta_1: np.ndarray
    theta_2: np.ndarray
    f_II: np.ndarray
    f_II_printed: np.ndarray
    k_II: np.ndarray
    V: np.ndarray


def cam_offset(c: CamParams) -> float:
    """Distance d = 5R/8 [m] of the cam circle's centre from the rotation axis implied by (24)."""
    return 5.0 * c.R / 8.0


def cam_profile(theta, q, c: CamParams):
    """Polar radius rho(theta, q) [m] of the cam surface, (24)."""
    phi = np.asarray(theta, dtype=float) - np.asarray(q, dtype=float)
    # (24)
    return c.R / 8.0 * (5.0 * np.cos(phi) + np.sqrt(64.0 - 25.0 * np.sin(phi) ** 2))


def cam_profile_slope(theta, q, c: CamParams):
    """Slope s(theta, q) of the tangent to the cam surface, the expression under (25) (dimensionless)."""
    phi = np.asarray(theta, dtype=float) - np.asarray(q, dtype=float)
    th = np.asarray(theta, dtype=float)
    root_ = np.sqrt(64.0 - 25.0 * np.sin(phi) ** 2)
    rho = c.R / 8.0 * (5.0 * np.cos(phi) + root_)
    drho = c.R / 8.0 * (-5.0 * np.sin(phi) - 25.0 * np.sin(phi) * np.cos(phi) / root_)
    return (drho * np.sin(th) + rho * np.cos(th)) / (drho * np.cos(th) - rho * np.sin(th))


def cam_state(q, c: CamParams) -> CamState:
    """Exact cam state (closed form of the circle-roller contact) at output angles q [rad].

    Parameters
    ----------
    q : output angle(s) [rad]
    c : CamParams with R [m], r [m], k_c [N/m]
    """
    if c.R <= 0 or c.r < 0 or c.k_c <= 0:
        raise ValueError(f"cam parameters must be positive, got R={c.R}, r={c.r}, k_c={c.k_c}")
    q = np.asarray(q, dtype=float)
    d = cam_offset(c)
    D = c.R + c.r
    W = np.sqrt(D**2 - (d * np.sin(q)) ** 2)  # > 0 since D > d
    # roller-centre distance from the axis, c(q) in (25)
    cq = d * np.cos(q) + W
    # contact normal at the roller (points from roller centre to cam centre): tan theta_2 = d sin q / W
    theta_2 = np.arctan2(d * np.sin(q), W)
    # contact point P = roller centre - r (cos theta_2, -sin theta_2)
    px = cq - c.r * np.cos(theta_2)
    py = c.r * np.sin(theta_2)
    theta_1 = np.arctan2(py, px)
    tan2 = d * np.sin(q) / W
    V = 0.5 * c.k_c * cq**2
    # torque = -dV/dq = k_c c^2 tan theta_2 (dc/dq = -c d sin q / W)
    f = c.k_c * cq**2 * tan2
    dc = -cq * d * np.sin(q) / W
    dtan = d * np.cos(q) * D**2 / W**3
    k = -c.k_c * (2.0 * cq * dc * tan2 + cq**2 * dtan)
    # printed moment of Section IV-B, (1/2) k_c c^2 sin(2 theta_2)
    f_printed = 0.5 * c.k_c * cq**2 * np.sin(2.0 * theta_2)
    return CamState(q=q, c=cq, theta_1=theta_1, theta_2=theta_2, f_II=f, f_II_printed=f_printed, k_II=k, V=V)


def contact_residuals(x, q: float, c: CamParams):
    """Residuals of the sign-corrected contact equations (25) in the unknowns x = (theta_1, theta_2, c/R)."""
    theta_1, theta_2, cR = x
    rho = cam_profile(theta_1, q, c)
    return np.array(
        [
            (rho * np.sin(theta_1) - c.r * np.sin(theta_2)) / c.R,
            (rho * np.cos(theta_1) + c.r * np.cos(theta_2)) / c.R - cR,
            # tangency: cam tangent slope is perpendicular to the contact normal, s tan theta_2 = 1,
            # written as cos/sin form so it stays finite at theta_1 = 0
            _tangency(theta_1, theta_2, q, c),
        ]
    )


def _tangency(theta_1, theta_2, q, c: CamParams):
    phi = theta_1 - q
    root_ = np.sqrt(64.0 - 25.0 * np.sin(phi) ** 2)
    rho = c.R / 8.0 * (5.0 * np.cos(phi) + root_)
    drho = c.R / 8.0 * (-5.0 * np.sin(phi) - 25.0 * np.sin(phi) * np.cos(phi) / root_)
    tx = drho * np.cos(theta_1) - rho * np.sin(theta_1)  # tangent vector (dx/dtheta, dy/dtheta)
    ty = drho * np.sin(theta_1) + rho * np.cos(theta_1)
    # normal direction at the contact (cos theta_2, -sin theta_2) must be orthogonal to the tangent
    return (tx * np.cos(theta_2) - ty * np.sin(theta_2)) / c.R


def solve_contact(q: float, c: CamParams, guess=None):
    """Solve the sign-corrected (25) numerically on the profile (24): returns (theta_1, theta_2, c [m]).

    Independent of the closed form in `cam_state` (used to check it). Raises NumericsError when the
    root finder does not converge.
    """
    if guess is None:
        guess = (q, 0.0, (13.0 / 8.0 + c.r / c.R))
    sol = root(contact_residuals, np.asarray(guess, dtype=float), args=(float(q), c), method="hybr", tol=1e-14)
    if np.max(np.abs(contact_residuals(sol.x, float(q), c))) > 1e-11:
        raise NumericsError(f"cam contact equations (25) did not converge at q = {q:.6g} rad: {sol.message}")
    theta_1, theta_2, cR = sol.x
    return float(theta_1), float(theta_2), float(cR * c.R)


def k_II3_energy(c: CamParams) -> float:
    """Energy-consistent cubic coefficient of f_II = -dV/dq [Nm/rad^3] (replaces the printed (26)).

    k_II3 = -5 k_c R^2 (13 + 8 rho)[512 (1+rho)^3 + 2240 (1+rho)^2 + 600 (1+rho) - 375] / (196608 (1+rho)^3),
    rho = r/R; from the Taylor series of c(q) = d cos q + sqrt((R+r)^2 - d^2 sin^2 q) (derivation in
    docs/paper-notes.md (exact mechanism models)). The printed (26) equals this minus k_II1 (d / (R + r))^2.
    """
    rho = c.r / c.R
    u = 1.0 + rho
    return float(
        -5.0 * c.k_c * c.R**2 * (13.0 + 8.0 * rho) * (512.0 * u**3 + 2240.0 * u**2 + 600.0 * u - 375.0)
        / (196608.0 * u**3)
    )
