"""Positive-stiffness mechanism: variable-length leaf spring (elastica) driven by the output link OA-AB.

Braun, Chalvet & Dahiya 2018, Section IV-A, (17)-(21). Reading established here (see
docs/paper-notes.md (exact mechanism models), "Leaf spring"):

* The leaf leaves the slider sleeve (frictionless, at the beam origin, tangent along +x) and is
  clamped to the rigid connector at B, whose continuation B->A of length e is tangent to the leaf at B.
  The output axis O lies on the leaf axis at distance L0 (1 - q_m) + e + a from the sleeve; OA points
  back towards the sleeve, A = O + a(-cos q, sin q). Then (20) is exactly "A lies on the link circle".
* (F_x, F_y) is the force the link applies at A (transmitted to B), M_L = e F_y cos th_L - e F_x sin th_L
  its moment about B, and the leaf obeys EI th'' = -F_y cos th + F_x sin th, whose first integral is
  (17)-(19). We integrate this ODE by shooting (it needs no monotone th(s), unlike (17)-(19)).
* The leaf slides through the sleeve; its tail is pulled by the extension springs (force F_e); the
  active length L is an unknown fixed by the axial balance (21), F_e - F_x = M_0^2 / (2EI), where
  M_0 = M_L + F_y x_L - F_x y_L is the bending moment at the sleeve and M_0^2/(2EI) the (configurational)
  force on the slider, i.e. the motor force F_m.
* Extension-spring elongation: 'pull_in' (default) uses L - L0 (1 - q_m), the length of leaf drawn out
  of the sleeve, the only form consistent with a conservative mechanism; 'printed' uses the printed
  L + a (1 - cos q) - x_L, which is L - L0 (1 - q_m) - e (1 - cos th_L) under (20).
* Torque on the link in the +q direction: f_I = -F_y a cos q - F_x a sin q (as printed).

Unknowns per point (dimensionless): u = (m0, fx, fy, l) = (M_0 L0/EI, F_x L0^2/EI, F_y L0^2/EI, L/L0).
Residuals: moment, x and y at B from (20), and the axial balance (21) (or L = L0(1 - q_m) if the
leaf is clamped at the slider, sliding=False, to test the alternative reading).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from pnsa_cli import tolerances as tol
from pnsa_cli.errors import NumericsError
from pnsa_cli.mechanisms.closed_form import LeafParams

FE_READINGS = ("pull_in", "printed")


@dataclass(frozen=True)
class LeafState:
    """Exact leaf-spring mechanism state; every array has the broadcast shape of (q, q_m).

    f_I [Nm] torque on the link in the +q direction; k_I [Nm/rad] = -df_I/dq (implicit-function
    derivative along the solution); F_m [N] motor (slider) force (21); L [m] active length; F_e [N]
    extension-spring force; F_x, F_y [N] force at A; M_0 [Nm] moment at the sleeve; theta_L [rad] tip
    angle at B; x_L, y_L [m] position of B; converged [bool]; iterations [int] Newton iterations used.
    """

    q: np.ndarray
    q_m: np.ndarray
    f_I: np.ndarray
    k_I: np.ndarray
    F_m: np.ndarray
    L: np.ndarray
    F_e: np.ndarray
    F_x: np.ndarray
    F_y: np.ndarray
    M_0: np.ndarray
    theta_L: np.ndarray
    x_L: np.ndarray
    y_L: np.ndarray
    converged: np.ndarray
    iterations: np.ndarray


class LeafSpringSolver:
    """Batched shooting/Newton solver of (17)-(21) for one LeafParams.

    Parameters
    ----------
    p : LeafParams (L0 [m], E [Pa], I [m^4], k_e [N/m], F_e0 [N], a [m], e [m])
    fe_reading : 'pull_in' or 'printed' extension-spring elongation (module docstring)
    sliding : True: L from the axial balance (21); False: leaf clamped at the slider, L = L0 (1 - q_m)
    n_steps : fixed RK4 steps along the active leaf
    """

    def __init__(self, p: LeafParams, fe_reading: str = "pull_in", sliding: bool = True,
                 n_steps: int = tol.MECH_LEAF_RK4_STEPS):
        if fe_reading not in FE_READINGS:
            raise ValueError(f"fe_reading must be one of {FE_READINGS}, got {fe_reading!r}")
        for name in ("L0", "E", "I"):
            if getattr(p, name) <= 0:
                raise ValueError(f"LeafParams.{name} must be positive, got {getattr(p, name)}")
        if p.a <= 0 or p.e < 0 or p.k_e < 0:
            raise ValueError(f"need a > 0, e >= 0, k_e >= 0; got a={p.a}, e={p.e}, k_e={p.k_e}")
        self.p = p
        self.fe_reading = fe_reading
        self.sliding = sliding
        self.n_steps = int(n_steps)
        self.EI = p.E * p.I
        self.abar = p.a / p.L0
        self.ebar = p.e / p.L0
        self.fe0 = p.F_e0 * p.L0**2 / self.EI
        self.kebar = p.k_e * p.L0**3 / self.EI

    # ----------------------------------------------------------------------------- core numerics
    def _integrate(self, u, with_energy: bool = False):
        """RK4 of th' = l m, m' = l(-fy cos th + fx sin th), x' = l cos th, y' = l sin th on sigma in [0, 1].

        With with_energy, also returns the dimensionless bending energy U L0/EI = int m^2/2 ds/L0.
        """
        m0, fx, fy, ell = u
        th = np.zeros_like(m0)
        m = m0.copy()
        x = np.zeros_like(m0)
        y = np.zeros_like(m0)
        energy = np.zeros_like(m0)
        h = ell / self.n_steps
        for _ in range(self.n_steps):
            c1, s1 = np.cos(th), np.sin(th)
            k1t, k1m = m, -fy * c1 + fx * s1
            th2 = th + 0.5 * h * k1t
            m2 = m + 0.5 * h * k1m
            c2, s2 = np.cos(th2), np.sin(th2)
            k2t, k2m = m2, -fy * c2 + fx * s2
            th3 = th + 0.5 * h * k2t
            m3 = m + 0.5 * h * k2m
            c3, s3 = np.cos(th3), np.sin(th3)
            k3t, k3m = m3, -fy * c3 + fx * s3
            th4 = th + h * k3t
            m4 = m + h * k3m
            c4, s4 = np.cos(th4), np.sin(th4)
            k4t, k4m = m4, -fy * c4 + fx * s4
            th = th + h / 6.0 * (k1t + 2.0 * k2t + 2.0 * k3t + k4t)
            m = m + h / 6.0 * (k1m + 2.0 * k2m + 2.0 * k3m + k4m)
            x = x + h / 6.0 * (c1 + 2.0 * c2 + 2.0 * c3 + c4)
            y = y + h / 6.0 * (s1 + 2.0 * s2 + 2.0 * s3 + s4)
            if with_energy:
                energy = energy + h / 12.0 * (k1t**2 + 2.0 * k2t**2 + 2.0 * k3t**2 + k4t**2)
        if with_energy:
            return th, m, x, y, energy
        return th, m, x, y

    def potential(self, u, q, q_m):
        """Stored energy [J] of the mechanism at a solution u: bending energy of the active leaf plus the
        extension springs, F_e0 D + k_e D^2 / 2 with D the elongation of the chosen reading."""
        p = self.p
        _, _, xL, _, U = self._integrate(u, with_energy=True)
        fe = self._fe(u, xL, q, q_m)
        D = (fe - self.fe0) / self.kebar if self.kebar > 0 else None
        if D is None:
            ell = u[3]
            D = ell - (1.0 - q_m) if self.fe_reading == "pull_in" else ell + self.abar * (1.0 - np.cos(q)) - xL
        EI = self.EI
        return EI / p.L0 * U + p.F_e0 * p.L0 * D + 0.5 * p.k_e * (p.L0 * D) ** 2

    def _fe(self, u, xL, q, q_m):
        """Dimensionless extension-spring force F_e L0^2/EI."""
        ell = u[3]
        if self.fe_reading == "pull_in":
            stretch = ell - (1.0 - q_m)
        else:
            stretch = ell + self.abar * (1.0 - np.cos(q)) - xL
        return self.fe0 + self.kebar * stretch

    def residual(self, u, q, q_m):
        """Residuals (4, B) of the boundary conditions at B (20) and the axial balance (21)."""
        m0, fx, fy, ell = u
        thL, mL, xL, yL = self._integrate(u)
        ab, eb = self.abar, self.ebar
        r1 = mL - eb * (fy * np.cos(thL) - fx * np.sin(thL))
        # (20)
        r2 = xL - ((1.0 - q_m) + ab * (1.0 - np.cos(q)) + eb * (1.0 - np.cos(thL)))
        r3 = yL - (ab * np.sin(q) - eb * np.sin(thL))
        if self.sliding:
            # (21): F_e - F_x = M_0^2 / (2 EI)
            r4 = fx - self._fe(u, xL, q, q_m) + 0.5 * m0**2
        else:
            r4 = ell - (1.0 - q_m)
        return np.array([r1, r2, r3, r4]), (thL, mL, xL, yL)

    def jacobian(self, u, q, q_m):
        """Forward-difference Jacobian dR/du (B, 4, 4), with the residual at u (4, B) and the tip state."""
        B = u.shape[1]
        hstep = tol.MECH_LEAF_JAC_STEP
        U = np.repeat(u[:, None, :], 5, axis=1)  # (4, 5, B)
        for j in range(4):
            U[j, j + 1, :] += hstep
        qq = np.broadcast_to(q, (5, B))
        qm = np.broadcast_to(q_m, (5, B))
        R, tip = self.residual(U.reshape(4, 5 * B), qq.reshape(-1), qm.reshape(-1))
        R = R.reshape(4, 5, B)
        J = (R[:, 1:, :] - R[:, :1, :]) / hstep  # (4 residuals, 4 unknowns, B)
        tip0 = tuple(t.reshape(5, B)[0] for t in tip)
        return np.transpose(J, (2, 0, 1)), R[:, 0, :], tip0

    def dR_dq(self, u, q, q_m):
        """Partial derivative of the residuals with respect to q at fixed u, (4, B)."""
        ab = self.abar
        z = np.zeros_like(u[0]) + 0.0 * q
        r4 = -self.kebar * ab * np.sin(q) if (self.sliding and self.fe_reading == "printed") else z
        return np.array([z, -ab * np.sin(q) + z, -ab * np.cos(q) + z, r4 + z])

    def dR_dqm(self, u, q, q_m):
        """Partial derivative of the residuals with respect to q_m at fixed u, (4, B)."""
        z = np.zeros_like(u[0]) + 0.0 * q
        if not self.sliding:
            r4 = z + 1.0
        elif self.fe_reading == "pull_in":
            r4 = z - self.kebar
        else:
            r4 = z
        return np.array([z, z + 1.0, z, r4])

    def trivial(self, q_m):
        """Exact straight solution at q = 0: M_0 = F_y = 0, F_x = F_e0, L = L0 (1 - q_m); (4, B)."""
        q_m = np.atleast_1d(np.asarray(q_m, dtype=float))
        return np.array([np.zeros_like(q_m), np.full_like(q_m, self.fe0), np.zeros_like(q_m), 1.0 - q_m])

    def newton(self, u0, q, q_m, maxiter: int = tol.MECH_LEAF_NEWTON_MAXITER):
        """Damped Newton from u0 (4, B); returns (u, J, converged, iterations) with J at the returned u."""
        u = np.array(u0, dtype=float, copy=True)
        B = u.shape[1]
        q = np.broadcast_to(np.asarray(q, dtype=float), (B,)).copy()
        q_m = np.broadcast_to(np.asarray(q_m, dtype=float), (B,)).copy()
        active = np.ones(B, dtype=bool)
        iters = np.zeros(B, dtype=int)
        conv = np.zeros(B, dtype=bool)
        Jall = np.zeros((B, 4, 4))
        for _ in range(maxiter + 1):
            idx = np.nonzero(active)[0]
            if idx.size == 0:
                break
            J, R, _ = self.jacobian(u[:, idx], q[idx], q_m[idx])
            Jall[idx] = J
            err = np.max(np.abs(R), axis=0)
            ok = np.isfinite(err) & (err < tol.MECH_LEAF_NEWTON_TOL) & (u[3, idx] > 0)
            conv[idx[ok]] = True
            bad = ~np.isfinite(err) | (u[3, idx] <= 0)
            active[idx[ok | bad]] = False
            todo = ~(ok | bad)
            if not np.any(todo):
                break
            jdx = idx[todo]
            Jt, Rt = J[todo], R[:, todo].T
            try:
                du = -np.linalg.solve(Jt, Rt[..., None])[..., 0]
            except np.linalg.LinAlgError:
                du = np.stack([-np.linalg.lstsq(Ji, Ri, rcond=None)[0] for Ji, Ri in zip(Jt, Rt, strict=True)])
            big = np.max(np.abs(du), axis=1)
            scale = np.minimum(1.0, tol.MECH_LEAF_MAX_STEP / np.maximum(big, 1e-300))
            u[:, jdx] += (du * scale[:, None]).T
            iters[jdx] += 1
            if _ == maxiter:
                active[jdx] = False
        return u, Jall, conv, iters

    def tangent(self, J, u, q, q_m, wrt: str = "q"):
        """du/dq (or du/dq_m) along the solution by the implicit-function theorem, (4, B)."""
        rhs = self.dR_dq(u, q, q_m) if wrt == "q" else self.dR_dqm(u, q, q_m)
        return -np.linalg.solve(J, rhs.T[..., None])[..., 0].T

    def state(self, u, J, q, q_m, converged, iterations) -> LeafState:
        """Physical outputs (SI) from the dimensionless solution."""
        p, EI = self.p, self.EI
        B = u.shape[1]
        q = np.broadcast_to(np.asarray(q, dtype=float), (B,)).copy()
        q_m = np.broadcast_to(np.asarray(q_m, dtype=float), (B,)).copy()
        m0, fx, fy, ell = u
        thL, mL, xL, yL = self._integrate(u)
        Fs = EI / p.L0**2
        f = Fs * p.a * (-fy * np.cos(q) - fx * np.sin(q))
        with np.errstate(all="ignore"):
            du = self.tangent(J, u, q, q_m, "q")
        dfdq = Fs * p.a * (fy * np.sin(q) - fx * np.cos(q) - du[2] * np.cos(q) - du[1] * np.sin(q))
        conv = np.asarray(converged, dtype=bool) & np.isfinite(dfdq)
        return LeafState(
            q=q, q_m=q_m, f_I=f, k_I=-dfdq, F_m=Fs * 0.5 * m0**2, L=ell * p.L0,
            F_e=Fs * self._fe(u, xL, q, q_m), F_x=Fs * fx, F_y=Fs * fy, M_0=m0 * EI / p.L0,
            theta_L=thL, x_L=xL * p.L0, y_L=yL * p.L0, converged=conv, iterations=np.asarray(iterations),
        )

    # ----------------------------------------------------------------------------- drivers
    def solve_points(self, q, q_m, guess=None) -> LeafState:
        """Point-by-point solve without continuation (each point from the straight leaf unless guess)."""
        q, q_m = np.broadcast_arrays(np.atleast_1d(np.asarray(q, dtype=float)),
                                     np.atleast_1d(np.asarray(q_m, dtype=float)))
        shape = q.shape
        qf, qmf = q.reshape(-1), q_m.reshape(-1)
        self._check_qm(qmf)
        u0 = self.trivial(qmf) if guess is None else np.asarray(guess, dtype=float).reshape(4, -1)
        u, J, conv, it = self.newton(u0, qf, qmf)
        st = self.state(u, J, qf, qmf, conv, it)
        return _reshape(st, shape)

    def solve_path(self, q_grid, q_m, progress: Callable[[int, int], None] | None = None) -> tuple[LeafState, np.ndarray]:
        """Continuation along a 1D q grid [rad] for each slider position in q_m (batched over q_m).

        Starts from the exact straight solution at q = 0 and marches outwards in both directions with
        an implicit-function-theorem tangent predictor and a Newton corrector (warm start); grid steps
        above MECH_CONT_MAX_DQ are subdivided. Returns (LeafState with arrays (n_qm, n_q), u (4, n_qm, n_q)).
        """
        q_grid = np.asarray(q_grid, dtype=float)
        q_m = np.atleast_1d(np.asarray(q_m, dtype=float))
        self._check_qm(q_m)
        if q_grid.ndim != 1 or q_grid.size == 0 or np.any(np.diff(q_grid) <= 0):
            raise ValueError("q_grid must be a non-empty increasing 1D array")
        nq, nm = q_grid.size, q_m.size
        U = np.full((4, nm, nq), np.nan)
        JJ = np.full((nm, nq, 4, 4), np.nan)
        CV = np.zeros((nm, nq), dtype=bool)
        IT = np.zeros((nm, nq), dtype=int)
        u_origin = self.trivial(q_m)
        z = np.zeros(nm)
        J0, _, _ = self.jacobian(u_origin, z, q_m)
        done = 0
        i0 = int(np.searchsorted(q_grid, 0.0))
        for order in (range(i0, nq), range(i0 - 1, -1, -1)):
            u_prev, J_prev, q_prev = u_origin.copy(), J0.copy(), np.zeros(nm)
            alive = np.ones(nm, dtype=bool)
            for i in order:
                qt = q_grid[i]
                nsub = max(1, int(np.ceil(abs(qt - q_prev[0]) / tol.MECH_CONT_MAX_DQ - 1e-12)))
                q_from = q_prev.copy()
                for k in range(1, nsub + 1):
                    qk = q_from + (qt - q_from) * k / nsub
                    with np.errstate(all="ignore"):
                        t = self.tangent(J_prev, u_prev, q_prev, q_m, "q")
                    t = np.where(np.isfinite(t), t, 0.0)
                    guess = u_prev + t * (qk - q_prev)
                    u_new, J_new, conv, it = self.newton(guess, qk, q_m)
                    alive &= conv
                    upd = conv
                    u_prev[:, upd] = u_new[:, upd]
                    J_prev[upd] = J_new[upd]
                    q_prev[upd] = qk[upd]
                    IT[:, i] += it
                U[:, :, i] = np.where(alive, u_new, np.nan)
                JJ[:, i] = J_new
                CV[:, i] = alive
                done += 1
                if progress is not None:
                    progress(done, nq)
        Qg = np.broadcast_to(q_grid, (nm, nq)).reshape(-1)
        Qm = np.broadcast_to(q_m[:, None], (nm, nq)).reshape(-1)
        Uf = U.reshape(4, -1)
        Uf_safe = np.where(np.isfinite(Uf), Uf, self.trivial(Qm))
        Jf = JJ.reshape(-1, 4, 4)
        Jf = np.where(np.isfinite(Jf), Jf, np.eye(4))
        st = self.state(Uf_safe, Jf, Qg, Qm, CV.reshape(-1), IT.reshape(-1))
        return _reshape(st, (nm, nq)), U

    def _check_qm(self, q_m):
        if np.any(q_m < 0) or np.any(q_m > tol.MECH_QM_MAX):
            raise NumericsError(
                f"slider position outside [0, {tol.MECH_QM_MAX}] (no active leaf length left near q_m = 1): "
                f"got {np.min(q_m):.4g}..{np.max(q_m):.4g}"
            )


def _reshape(st: LeafState, shape) -> LeafState:
    return LeafState(**{k: np.asarray(v).reshape(shape) for k, v in st.__dict__.items()})


def leaf_torque(q, q_m, p: LeafParams, fe_reading: str = "pull_in", sliding: bool = True) -> LeafState:
    """Exact positive-mechanism state at (q [rad], q_m [1]) points, each solved by continuation from q = 0.

    Convenience wrapper: each distinct q_m is continued along the sorted distinct q values (plus 0).
    """
    q, q_m = np.broadcast_arrays(np.atleast_1d(np.asarray(q, dtype=float)), np.atleast_1d(np.asarray(q_m, dtype=float)))
    solver = LeafSpringSolver(p, fe_reading=fe_reading, sliding=sliding)
    qs = np.unique(np.concatenate([q.reshape(-1), [0.0]]))
    qms = np.unique(q_m.reshape(-1))
    st, _ = solver.solve_path(qs, qms)
    iq = np.searchsorted(qs, q.reshape(-1))
    im = np.searchsorted(qms, q_m.reshape(-1))
    out = {k: np.asarray(v)[im, iq].reshape(q.shape) for k, v in st.__dict__.items()}
    return LeafState(**out)


def k_I1_beam_column(q_m, p: LeafParams):
    """Exact slope of the positive mechanism at q = 0 [Nm/rad], leaf in tension T = F_e0 (beam-column).

    k = a T + a^2 K_A with K_A = T (C + e k S) / [(L + e)(C + e k S) - (S + e k C)/k], k = sqrt(T/EI),
    C = cosh kL, S = sinh kL, L = L0 (1 - q_m): the lateral stiffness at A of the tensioned cantilever
    with its rigid arm e. As T -> 0, K_A -> 3EI / ((L + e)^3 - e^3) and k reduces to (23); for T > 0 it
    exceeds (23) because (23) ignores the tension's geometric stiffening of the leaf.
    """
    q_m = np.asarray(q_m, dtype=float)
    EI = p.E * p.I
    T = p.F_e0
    L = p.L0 * (1.0 - q_m)
    e = p.e
    if T <= 0:
        if T < 0:
            raise NumericsError(f"beam-column slope needs leaf tension F_e0 >= 0, got {T} N")
        K_A = 3.0 * EI / ((L + e) ** 3 - e**3)
        return p.a * T + p.a**2 * K_A
    k = np.sqrt(T / EI)
    C, S = np.cosh(k * L), np.sinh(k * L)
    K_A = T * (C + e * k * S) / ((L + e) * (C + e * k * S) - (S + e * k * C) / k)
    return p.a * T + p.a**2 * K_A
