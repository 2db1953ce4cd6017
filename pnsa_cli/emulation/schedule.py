"""A fixed nonlinear joint spring w(q_j) delivered by one PNSA through a slider schedule q_m(q_j).

Schmit & Okada 2012 design a passive spring w_i(q_i) ((13), (24)) for a repetitive task and realise it
by cutting spools (Section 6). A PNSA (Braun, Chalvet & Dahiya 2018, Section IV) reshapes its torque
f_a(q, q_m) with one slider; if the slider follows q_m(q_j), the same in every cycle, the joint feels
tau_j(q_j, q_m(q_j)) = tau_j0 + n_t f_a(n_t (q_j - q_j0), q_m(q_j)) (maps.Transmission), a conservative
spring of the joint angle alone. This module finds that schedule: q_m with tau_j = w wherever the
slider range [q_m_min, q_m_max] allows it, and the best slider position (smallest |tau_j - w|) where
it does not.

Branch rule. At one joint angle several slider positions can give the same torque (the exact map is
not monotone in q_m at large deflection). The choice is lexicographic:
1. reach w (a root) rather than saturate;
2. among the roots prefer those where the PNSA's own equilibrium is stable, i.e. the joint stiffness
   at a fixed slider n_t^2 k_a(q, q_m) + k_load(q_j) > 0, with k_load an optional load stiffness
   (default 0). Stiffness at a fixed slider is the one that matters: with the slider scheduled on q_j
   the joint always sees -dw/dq_j, but against anything faster than the slider's position loop, and
   whenever the slider holds still, the joint sees n_t^2 k_a (Braun 2018, Section III: k_a > 0 is a
   stable trivial or nontrivial equilibrium). A spring with negative stiffness, -dw/dq_j < 0 (joint 3 of
   the paper arm), can still be emulated on a branch with k_a > 0: the slider supplies the difference;
3. among those, the sequence of choices along the q_j grid with the least total slider travel
   sum |Delta q_m| (dynamic programming over every root at every node), so q_m(q_j) is continuous
   unless every admissible path has to jump; a greedy continuation cannot see a fold ahead.
Roots are found on the spline TorqueMap (a scan of EMU_QM_SCAN_N slider positions, then Brent), then
solved again on the exact model (safeguarded Newton on q_m with the exact df_a/dq_m, each point
warm-started from its previous iterate), so every torque the schedule reports is exact.

Origin. At the PNSA's origin q = 0 the torque does not depend on the slider (C.6: the leaf is
straight for every q_m), so there the schedule matches the stiffness, n_t^2 k_a(0, q_m) = -dw/dq_j, the
limit of the roots as q -> 0. This needs w(q_j0) = tau_j0: choose q_j0 at a zero of w - tau_j0. If it
is not one, the node is unreachable and the roots on either side run to opposite slider bounds within
a small joint angle (measured on the paper arm's yaw joint with q_j0 2.4 mrad off the zero: a peak
slider speed of 53 m/s instead of 1.8 m/s).

Table. The schedule is a piecewise cubic Hermite table in q_j: node values q_m and slopes
dq_m/dq_j from the implicit function of tau_j(q_j, q_m) = w(q_j),
    dq_m/dq_j = (dw/dq_j - n_t^2 df_a/dq) / (n_t df_a/dq_m),
0 where the slider sits on a bound, and -n_t f_{q q_m} / f_{q_m q_m} (spline) where it saturates at an
interior torque extremum. Where a root reaches a slider bound, a kink node is inserted (Brent on the
exact torque at that bound) with one-sided slopes. Every interval's midpoint is checked against a
direct exact solve there (torque within EMU_INTERP_RTOL of the joint torque scale, q_m within
EMU_INTERP_QM_ATOL) and bisected until it passes or EMU_REFINE_MAX_ROUNDS are spent; an interval that
never passes is flagged `resolved = False`: a branch jump (q_m discontinuous), a fold (dq_m/dq_j
grows without bound as the target leaves the band at an interior extremum), or a kink of a saturated
stretch (an interior extremum reaching a bound). Where two root branches cross (df_a/dq_m = 0 at a
root, the implicit slope 0/0) the node gets the secant slope of its neighbours. The table itself moves
continuously through such an interval (its cubic, clipped to the slider range), so a controller that
runs it is well defined; the flag says the spring is not met there to the tolerance.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from pnsa_cli import tolerances as tol
from pnsa_cli.dynamics.models import TorqueMap
from pnsa_cli.emulation.maps import PointMap, SliderDrive, Transmission, require_converged
from pnsa_cli.errors import NumericsError

Spring = Callable[[np.ndarray], np.ndarray]


def _hermite_table(nodes, q_m, s_left, s_right, x, q_m_min, q_m_max):
    """The table's q_m(x) (clipped to [q_m_min, q_m_max]) and dq_m/dx (0 where clipped) at x."""
    x = np.asarray(x, float)
    lo, hi = nodes[0], nodes[-1]
    slack = tol.HERMITE_RANGE_REL_TOL * (hi - lo)
    if np.any(x < lo - slack) or np.any(x > hi + slack):
        raise NumericsError(f"joint angle {np.min(x):.5g}..{np.max(x):.5g} rad outside the schedule's range [{lo:.5g}, {hi:.5g}] rad")
    x = np.clip(x, lo, hi)
    i = np.clip(np.searchsorted(nodes, x, side="right") - 1, 0, nodes.size - 2)
    h = nodes[i + 1] - nodes[i]
    t = (x - nodes[i]) / h
    y0, y1 = q_m[i], q_m[i + 1]
    m0, m1 = s_right[i] * h, s_left[i + 1] * h
    # cubic Hermite weights of Schmit & Okada 2012 (17)-(20) and their derivatives (66)-(69)
    a, b, g, d = t**2 * (3 - 2 * t), 2 * t**3 - 3 * t**2 + 1, t**2 * (t - 1), t * (t - 1) ** 2
    da, db, dg, dd = 6 * t * (1 - t), 6 * t * (t - 1), 3 * t**2 - 2 * t, 3 * t**2 - 4 * t + 1
    v = a * y1 + b * y0 + g * m1 + d * m0
    dv = (da * y1 + db * y0 + dg * m1 + dd * m0) / h
    clipped = (v < q_m_min) | (v > q_m_max)
    return np.clip(v, q_m_min, q_m_max), np.where(clipped, 0.0, dv)


def _state_interp(nodes, state, x):
    if state.shape[0] == 0:
        return None
    x = np.clip(np.asarray(x, float), nodes[0], nodes[-1])
    return np.array([np.interp(x, nodes, s) for s in state])


@dataclass(frozen=True)
class SpringSchedule:
    """Slider schedule of a fixed spring, one entry per table node (ascending q_j); SI units.

    q_j [rad] joint angle; q [rad] PNSA angle; q_m [1] slider position; slope_left, slope_right [1/rad]
    dq_m/dq_j from the left and the right (equal except at kink nodes); target [Nm] w(q_j); realised [Nm]
    tau_j from the exact model at (q, q_m); residual [Nm] realised - target; reachable: an exact root
    lies in the slider range; stable: n_t^2 k_a + k_load > 0 at the node; k_joint [Nm/rad] n_t^2 k_a;
    n_roots: roots on the spline scan (0: saturated; > 1: a branch choice was made);
    tau_at_q_m_min, tau_at_q_m_max [Nm]: exact joint torque at the slider bounds; band_min, band_max [Nm]:
    the exact joint torque range over the slider range (at the spline's extremal q_m);
    resolved (n - 1,): the interval meets the table tolerances; torque_scale [Nm]: joint torque scale
    of the tolerances; state (k, n): exact solver warm starts (k = 0 without); transmission, slider.
    """

    q_j: np.ndarray
    q: np.ndarray
    q_m: np.ndarray
    slope_left: np.ndarray
    slope_right: np.ndarray
    target: np.ndarray
    realised: np.ndarray
    residual: np.ndarray
    reachable: np.ndarray
    stable: np.ndarray
    k_joint: np.ndarray
    n_roots: np.ndarray
    tau_at_q_m_min: np.ndarray
    tau_at_q_m_max: np.ndarray
    band_min: np.ndarray
    band_max: np.ndarray
    resolved: np.ndarray
    torque_scale: float
    state: np.ndarray
    transmission: Transmission
    slider: SliderDrive

    def q_m_at(self, q_j):
        """Slider position the table commands at joint angles q_j [rad] (clipped to the slider range)."""
        return _hermite_table(self.q_j, self.q_m, self.slope_left, self.slope_right, q_j, self.slider.q_m_min, self.slider.q_m_max)[0]

    def slope_at(self, q_j):
        """dq_m/dq_j [1/rad] of the table at q_j (0 where the clip to the slider range is active)."""
        return _hermite_table(self.q_j, self.q_m, self.slope_left, self.slope_right, q_j, self.slider.q_m_min, self.slider.q_m_max)[1]

    def resolved_at(self, q_j):
        """True where q_j lies in a table interval that met the tolerances (False in a jump or at a fold)."""
        q_j = np.clip(np.asarray(q_j, float), self.q_j[0], self.q_j[-1])
        i = np.clip(np.searchsorted(self.q_j, q_j, side="right") - 1, 0, self.q_j.size - 2)
        return self.resolved[i]

    def state_at(self, q_j):
        """Warm starts for exact solves at q_j (linear in q_j between nodes), or None without states."""
        return _state_interp(self.q_j, self.state, q_j)


# ----------------------------------------------------------------------------- candidates on the spline
@dataclass(frozen=True)
class _Candidates:
    """Spline scan of a batch of nodes: per node the candidate slider positions of its best class."""

    q_m: list  # per node: candidate q_m (stable roots, else unstable roots, else the best saturation)
    lo: list  # per node: exact-solve bracket per candidate (the candidate itself when saturated)
    hi: list
    is_root: np.ndarray
    n_roots: np.ndarray
    band_q_m: np.ndarray  # (n, 2): spline q_m of the smallest and the largest joint torque
    origin: np.ndarray  # the node sits at the PNSA's origin q = 0: candidates match the stiffness


def _extremum(dfdqm: Callable[[float], float], qm: np.ndarray, k: int) -> float:
    """An interior torque extremum in q_m near scan point k refined to df/dq_m = 0 (or a bound)."""
    if k == 0 or k == qm.size - 1:
        return float(qm[k])
    a, b = qm[k - 1], qm[k + 1]
    if dfdqm(a) * dfdqm(b) < 0.0:
        return float(brentq(dfdqm, a, b, xtol=tol.EMU_ROOT_QM_XTOL))
    return float(qm[k])


def _scan(spline: TorqueMap, tr: Transmission, slider: SliderDrive, q_j, w_val, dw_val, k_load, degenerate_origin: bool) -> _Candidates:
    q = tr.pnsa_angle(q_j)
    fstar = tr.pnsa_torque(w_val)
    origin = (np.abs(q) <= tol.EMU_ORIGIN_ATOL) & degenerate_origin
    qm = np.linspace(slider.q_m_min, slider.q_m_max, tol.EMU_QM_SCAN_N)
    Q, QM = np.broadcast_arrays(q[:, None], qm[None, :])
    F = spline.torque(Q.ravel(), QM.ravel()).reshape(Q.shape)
    # at the PNSA's origin f_a does not depend on q_m (C.6: the leaf is straight), so the slider can only
    # match the spring's stiffness there: n_t^2 k_a(0, q_m) = -dw/dq_j, the limit of the roots as q -> 0
    Fq = spline.dtorque_dq(Q.ravel(), QM.ravel()).reshape(Q.shape)
    widen = tol.EMU_ROOT_BRACKET_CELLS * (qm[1] - qm[0])
    cands, los, his, is_root, n_roots, band = [], [], [], [], [], []
    for i in range(q.size):
        qi, fi = float(q[i]), float(fstar[i])
        if origin[i]:
            gi_val = Fq[i] - float(dw_val[i]) / tr.n_t**2
            g = lambda x, qi=qi, t=float(dw_val[i]) / tr.n_t**2: float(spline.dtorque_dq(qi, x)) - t
            dg = lambda x, qi=qi: float(spline.torque_derivative(qi, x, dq=1, dq_m=1))
        else:
            gi_val = F[i] - fi
            g = lambda x, qi=qi, fi=fi: float(spline.torque(qi, x)) - fi
            dg = lambda x, qi=qi: float(spline.dtorque_dq_m(qi, x))
        s = np.sign(gi_val)
        roots = [float(brentq(g, qm[k], qm[k + 1], xtol=tol.EMU_ROOT_QM_XTOL))
                 for k in range(qm.size - 1) if s[k] != s[k + 1] and s[k + 1] != 0.0]
        if s[-1] == 0.0:
            roots.append(float(qm[-1]))
        roots = np.array(roots)
        n_roots.append(roots.size)
        tau = tr.joint_torque(F[i])
        dfq = lambda x, qi=qi: float(spline.dtorque_dq_m(qi, x))
        band.append((_extremum(dfq, qm, int(np.argmin(tau))), _extremum(dfq, qm, int(np.argmax(tau)))))
        if roots.size:
            k_j = tr.joint_stiffness(-spline.dtorque_dq(np.full(roots.size, qi), roots)) + k_load[i]
            pick = roots[k_j > 0.0] if np.any(k_j > 0.0) else roots
            cands.append(pick)
            # the exact root is bracketed first in the widened scan cell, clipped at the midpoints to the
            # neighbouring roots so that a bracket never holds two roots (it would not change sign)
            mids = np.concatenate([[slider.q_m_min], 0.5 * (roots[1:] + roots[:-1]), [slider.q_m_max]])
            k = np.searchsorted(roots, pick)
            los.append(np.maximum(pick - widen, mids[k]))
            his.append(np.minimum(pick + widen, mids[k + 1]))
            is_root.append(True)
        else:
            best = np.array([_extremum(dg, qm, int(np.argmin(np.abs(gi_val))))])
            cands.append(best)
            los.append(best)
            his.append(best)
            is_root.append(False)
    return _Candidates(cands, los, his, np.array(is_root, bool), np.array(n_roots, int), np.array(band, float).reshape(-1, 2), origin)


def _least_travel(cands: list) -> np.ndarray:
    """Index of the chosen candidate per node: the path of least total slider travel sum |Delta q_m| (Viterbi)."""
    cost = np.zeros(cands[0].size)
    back = []
    for i in range(1, len(cands)):
        d = np.abs(cands[i][:, None] - cands[i - 1][None, :]) + cost[None, :]
        back.append(np.argmin(d, axis=1))
        cost = np.min(d, axis=1)
    idx = np.empty(len(cands), dtype=int)
    idx[-1] = int(np.argmin(cost))
    for i in range(len(cands) - 1, 0, -1):
        idx[i - 1] = back[i - 1][idx[i]]
    return idx


# ----------------------------------------------------------------------------- exact solves
@dataclass(frozen=True)
class _Nodes:
    """Exact solutions at table nodes (ascending q_j after `_merge`)."""

    q_j: np.ndarray
    q_m: np.ndarray
    f: np.ndarray  # exact f_a [Nm]
    f_q: np.ndarray
    f_qm: np.ndarray
    reachable: np.ndarray
    n_roots: np.ndarray
    band_q_m: np.ndarray  # (n, 2)
    s_left: np.ndarray  # dq_m/dq_j from the left and the right
    s_right: np.ndarray
    state: np.ndarray  # (k, n)

    def take(self, mask) -> _Nodes:
        return _Nodes(**{k: (v[:, mask] if k == "state" else v[mask]) for k, v in self.__dict__.items()})


def _merge(parts: list[_Nodes]) -> _Nodes:
    k = max(p.state.shape[0] for p in parts)
    vals = {}
    for name in _Nodes.__dataclass_fields__:
        if name == "state":
            vals[name] = np.concatenate([p.state if p.state.shape[0] == k else np.zeros((k, p.q_j.size)) for p in parts], axis=1)
        else:
            vals[name] = np.concatenate([getattr(p, name) for p in parts], axis=0)
    order = np.argsort(vals["q_j"], kind="stable")
    return _Nodes(**{n: (v[:, order] if n == "state" else v[order]) for n, v in vals.items()})


def _exact_roots(exact: PointMap, q, fstar, x, a, b, state):
    """Newton on q_m with the exact df_a/dq_m, batched; safeguarded by bisection where [a, b] brackets a
    sign change of the exact torque, else kept inside [a, b] (a root near a fold, where the spline's two
    roots may both lie in one bracket).

    Returns (q_m, f, f_q, f_qm, state, converged); converged: |f_a - f*| met the tolerance.
    """
    p = exact.evaluate(q, x, state)
    require_converged(p, q, x, "solving the slider schedule")
    f, fq, fqm, st = p.f_a.copy(), p.df_dq.copy(), p.df_dq_m.copy(), p.state.copy()
    sub = lambda arr, idx: None if arr.shape[0] == 0 else arr[:, idx]
    all_ = np.arange(q.size)
    pa, pb = exact.evaluate(q, a, sub(st, all_)), exact.evaluate(q, b, sub(st, all_))
    require_converged(pa, q, a, "bracketing the slider schedule")
    require_converged(pb, q, b, "bracketing the slider schedule")
    ga, gb, gx = pa.f_a - fstar, pb.f_a - fstar, f - fstar
    a, b, x = a.copy(), b.copy(), x.copy()
    atol = tol.EMU_ROOT_TORQUE_RTOL * max(1.0, float(np.max(np.abs(f))))
    bracketed = ga * gb <= 0.0
    done = np.abs(gx) <= atol
    for _ in range(tol.EMU_ROOT_MAXITER):
        act = np.nonzero(~done)[0]
        if act.size == 0:
            break
        with np.errstate(all="ignore"):
            xn = x[act] - gx[act] / fqm[act]
        inside = np.isfinite(xn) & (xn > a[act]) & (xn < b[act])
        xn = np.where(inside, xn, np.where(bracketed[act], 0.5 * (a[act] + b[act]), np.clip(np.nan_to_num(xn), a[act], b[act])))
        pn = exact.evaluate(q[act], xn, sub(st, act))
        require_converged(pn, q[act], xn, "solving the slider schedule")
        gn = pn.f_a - fstar[act]
        left = (np.sign(gn) == np.sign(ga[act])) & bracketed[act]
        left |= ~bracketed[act]  # without a bracket a and b stay the search interval
        shrink = bracketed[act]
        a[act], ga[act] = np.where(left & shrink, xn, a[act]), np.where(left & shrink, gn, ga[act])
        b[act], gb[act] = np.where(~left & shrink, xn, b[act]), np.where(~left & shrink, gn, gb[act])
        x[act], gx[act], f[act], fq[act], fqm[act] = xn, gn, pn.f_a, pn.df_dq, pn.df_dq_m
        if st.shape[0]:
            st[:, act] = pn.state
        done[act] = (np.abs(gn) <= atol) | (b[act] - a[act] <= tol.EMU_ROOT_QM_XTOL)
    return x, f, fq, fqm, st, np.abs(gx) <= atol


def _slopes(q_j, q_m, f_q, f_qm, reachable, tr: Transmission, slider: SliderDrive, dw, spline: TorqueMap) -> np.ndarray:
    """dq_m/dq_j at nodes: implicit function of the root, 0 on a bound, the spline's extremum path otherwise."""
    out = np.zeros(q_j.size)
    with np.errstate(all="ignore"):
        implicit = (np.asarray(dw(q_j), float) - tr.n_t**2 * f_q) / (tr.n_t * f_qm)
    out[reachable] = implicit[reachable]
    interior = ~reachable & (q_m > slider.q_m_min) & (q_m < slider.q_m_max)
    if np.any(interior):
        q = tr.pnsa_angle(q_j[interior])
        fqqm = spline.torque_derivative(q, q_m[interior], dq=1, dq_m=1)
        fqmqm = spline.torque_derivative(q, q_m[interior], dq_m=2)
        with np.errstate(all="ignore"):
            out[interior] = np.where(fqmqm != 0.0, -tr.n_t * fqqm / fqmqm, 0.0)
    if not np.all(np.isfinite(out)):
        i = int(np.argmax(~np.isfinite(out)))
        raise NumericsError(f"slider schedule slope is not finite at q_j = {q_j[i]:.5g} rad (df_a/dq_m = 0 at a root: a fold of the map)")
    return out


def _second_derivative(dw, x: float, h: float, lo: float, hi: float) -> float:
    """w''(x) from w' by differences of step h [rad] that stay inside [lo, hi] (x in it): central where x -+ h both lie
    inside, else the one-sided three-point rule (-3 w'(x) + 4 w'(x +- h) - w'(x +- 2h)) / (+-2h), second order as well;
    h shrinks to a third of a range shorter than 3 h."""
    def d(v):
        return float(np.asarray(dw(np.array([v])), float)[0])

    h = min(h, (hi - lo) / 3.0)
    if x - h >= lo and x + h <= hi:
        return (d(x + h) - d(x - h)) / (2 * h)
    s = h if x - h < lo else -h
    return (-3.0 * d(x) + 4.0 * d(x + s) - d(x + 2 * s)) / (2 * s)


class _Problem:
    """One emulation problem: the spring, the PNSA, and the solves shared by the steps below."""

    def __init__(self, w, dw, tr, slider, exact, spline, k_load, q_j_range):
        self.w, self.dw, self.tr, self.slider, self.exact, self.spline, self.k_load = w, dw, tr, slider, exact, spline, k_load
        self.q_j_range = q_j_range  # where w and dw are asked for (the spring may end there)
        # C.6 for this map: does the slider leave the torque at the origin unchanged? (the exact PNSA's
        # leaf is straight at q = 0 for every q_m; a synthetic map need not be)
        qm = np.linspace(slider.q_m_min, slider.q_m_max, 5)
        p = exact.evaluate(np.zeros(qm.size), qm)
        require_converged(p, np.zeros(qm.size), qm, "checking the torque at the PNSA origin")
        self.degenerate_origin = bool(np.ptp(p.f_a) <= tol.EMU_ROOT_TORQUE_RTOL * max(1.0, float(np.max(np.abs(p.f_a)))))

    def load(self, q_j):
        return np.zeros(q_j.size) if self.k_load is None else np.asarray(self.k_load(q_j), float) * np.ones(q_j.size)

    def solve(self, q_j, ref=None) -> _Nodes:
        """Nodes at q_j: branch by least travel (ref None) or the candidate nearest ref, then exact."""
        tr = self.tr
        w_val, dw_val = np.asarray(self.w(q_j), float), np.asarray(self.dw(q_j), float)
        c = _scan(self.spline, tr, self.slider, q_j, w_val, dw_val, self.load(q_j), self.degenerate_origin)
        idx = _least_travel(c.q_m) if ref is None else np.array([int(np.argmin(np.abs(cq - r))) for cq, r in zip(c.q_m, ref, strict=True)])
        x = np.array([c.q_m[i][k] for i, k in enumerate(idx)])
        a = np.array([c.lo[i][k] for i, k in enumerate(idx)])
        b = np.array([c.hi[i][k] for i, k in enumerate(idx)])
        q, fstar = tr.pnsa_angle(q_j), tr.pnsa_torque(w_val)
        qm, f, fq, fqm, st, reach = _exact_roots(self.exact, q, fstar, x, a, b, None)
        # saturated nodes keep the spline's best slider position, evaluated exactly
        reach &= c.is_root
        qm = np.where(c.is_root, qm, x)
        s = _slopes(q_j, qm, fq, fqm, reach & ~c.origin, tr, self.slider, self.dw, self.spline)
        for i in np.nonzero(c.origin)[0]:
            qm[i], f[i], fq[i], fqm[i], st_i = self._origin(q[i], dw_val[i], x[i], a[i], b[i], c.is_root[i])
            if st.shape[0]:
                st[:, i] = st_i[:, 0]
            atol = tol.EMU_ROOT_TORQUE_RTOL * max(1.0, abs(float(f[i])))
            reach[i] = abs(float(tr.joint_torque(f[i])) - w_val[i]) <= abs(tr.n_t) * atol
            s[i] = self._origin_slope(q_j[i], qm[i])
        return _Nodes(q_j, qm, f, fq, fqm, reach, c.n_roots, c.band_q_m, s.copy(), s.copy(), st)

    def _origin(self, q, dw, x, a, b, is_root):
        """Slider position at the PNSA origin: n_t^2 k_a(0, q_m) = -dw/dq_j (Brent on the exact k_a)."""
        target = dw / self.tr.n_t**2
        memo = {}

        def g(qm):
            p = self.exact.evaluate(q, qm)
            require_converged(p, q, qm, "matching the spring's stiffness at the PNSA origin")
            memo[qm] = p
            return float(p.df_dq[0]) - target

        qm = x
        if is_root and a < b and g(a) * g(b) <= 0.0:
            qm = float(brentq(g, a, b, xtol=tol.EMU_ROOT_QM_XTOL))
        p = memo[qm] if qm in memo else self.exact.evaluate(q, qm)
        return qm, p.f_a[0], p.df_dq[0], p.df_dq_m[0], p.state

    def _origin_slope(self, q_j, q_m):
        """dq_m/dq_j at the origin from the second-order expansion of tau_j = w: with x = q_j - q_j0,
        n_t^2 f_q(0, q_m) + n_t^3 x f_qq / 2 = w' + w'' x / 2, so q_m' = (w'' - n_t^3 f_qq) / (2 n_t^2 f_{q q_m})
        (spline derivatives, w'' by a central difference of w', one-sided of the same order where the origin lies within
        a step of an end of the covered range: the spring may end there); 0 where f_{q q_m} = 0."""
        tr, h = self.tr, tol.EMU_ORIGIN_FD_STEP
        w2 = _second_derivative(self.dw, q_j, h, *self.q_j_range)
        fqq = float(self.spline.torque_derivative(0.0, q_m, dq=2))
        fqqm = float(self.spline.torque_derivative(0.0, q_m, dq=1, dq_m=1))
        return 0.0 if fqqm == 0.0 else (w2 - tr.n_t**3 * fqq) / (2 * tr.n_t**2 * fqqm)

    def kinks(self, n: _Nodes, intervals) -> list[_Nodes]:
        """Nodes where a root meets the slider bound its neighbour saturates on (one-sided slopes)."""
        out = []
        for i in intervals:
            if n.reachable[i] == n.reachable[i + 1]:
                continue
            sat, root = (i + 1, i) if n.reachable[i] else (i, i + 1)
            b = n.q_m[sat]
            if b not in (self.slider.q_m_min, self.slider.q_m_max) or n.q_m[root] == b:
                continue
            st = n.state[:, sat : sat + 1] if n.state.shape[0] else None
            memo = {}

            def h(qj, b=b, st=st, memo=memo):
                q = self.tr.pnsa_angle(qj)
                p = self.exact.evaluate(q, b, st)
                require_converged(p, q, b, "locating where the schedule reaches a slider bound")
                memo[qj] = p
                return float(self.tr.joint_torque(p.f_a[0]) - np.asarray(self.w(np.array([qj])), float)[0])

            lo, hi = float(n.q_j[i]), float(n.q_j[i + 1])
            if h(lo) * h(hi) > 0.0:
                continue
            qk = float(brentq(h, lo, hi, xtol=tol.EMU_KINK_XTOL))
            if min(qk - lo, hi - qk) <= tol.EMU_KINK_XTOL:
                continue  # the root reaches the bound at a node already there: nothing to insert
            p = memo[qk] if qk in memo else self.exact.evaluate(self.tr.pnsa_angle(qk), b, st)
            qkj = np.array([qk])
            c = _scan(self.spline, self.tr, self.slider, qkj, np.asarray(self.w(qkj), float), np.asarray(self.dw(qkj), float), self.load(qkj),
                      self.degenerate_origin)
            s = _slopes(qkj, np.array([b]), p.df_dq, p.df_dq_m, np.array([True]), self.tr, self.slider, self.dw, self.spline)
            zero = np.zeros(1)
            root_left = root == i
            out.append(_Nodes(qkj, np.array([b]), p.f_a, p.df_dq, p.df_dq_m, np.array([True]), c.n_roots, c.band_q_m,
                              s if root_left else zero, zero if root_left else s, p.state))
        return out


def _repair_slopes(n: _Nodes, tr: Transmission, scale: float) -> _Nodes:
    """Secant slopes where the implicit one is 0/0: at a root where the slider hardly moves the torque
    (|n_t df_a/dq_m| below EMU_SLOPE_FQM_RTOL of the torque scale), e.g. where two root branches cross,
    the slope's rounding error is unbounded; the neighbours on the chosen branch give a finite one, and
    the table check decides whether it is good enough."""
    ill = n.reachable & (np.abs(tr.n_t * n.f_qm) <= tol.EMU_SLOPE_FQM_RTOL * scale) & (n.s_left == n.s_right)
    if not np.any(ill) or n.q_j.size < 2:
        return n
    sec = np.gradient(n.q_m, n.q_j)
    s_left, s_right = n.s_left.copy(), n.s_right.copy()
    s_left[ill], s_right[ill] = sec[ill], sec[ill]
    return _Nodes(**{**n.__dict__, "s_left": s_left, "s_right": s_right})


def emulate_spring(
    w: Spring,
    dw_dq: Spring,
    q_j_range: tuple[float, float],
    transmission: Transmission,
    slider: SliderDrive,
    exact: PointMap,
    spline: TorqueMap,
    n_points: int = tol.EMU_SCHEDULE_POINTS,
    load_stiffness: Spring | None = None,
) -> SpringSchedule:
    """Slider schedule q_m(q_j) with tau_j(q_j, q_m(q_j)) = w(q_j) where the slider range allows (module docstring).

    Parameters
    ----------
    w, dw_dq : the joint spring torque w(q_j) [Nm] (the torque on the joint, Schmit & Okada 2012 (1),
        (13)) and its slope [Nm/rad], vectorised callables of q_j [rad].
    q_j_range : (q_j_min, q_j_max) [rad], the joint range the schedule covers (the task's range).
    transmission : q = n_t (q_j - q_j0), tau_j = tau_j0 + n_t f_a (maps.Transmission).
    slider : the slider range [q_m_min, q_m_max] the schedule may use (maps.SliderDrive).
    exact : the exact PNSA (maps.ExactComposite, or any PointMap); every reported torque comes from it.
    spline : the TorqueMap of the same PNSA (PNSA angle q, slider q_m), used to find the roots only.
    n_points : nodes of the initial uniform table (refined where needed).
    load_stiffness : optional k_load(q_j) [Nm/rad] added to n_t^2 k_a in the stability rule.
    """
    lo, hi = float(q_j_range[0]), float(q_j_range[1])
    if not (np.isfinite(lo) and np.isfinite(hi) and hi > lo):
        raise ValueError(f"q_j_range needs q_j_min < q_j_max, got {q_j_range!r}")
    if int(n_points) < 2:
        raise ValueError(f"n_points must be >= 2, got {n_points}")
    tr = transmission
    q_ends = np.sort(tr.pnsa_angle(np.array([lo, hi])))
    if q_ends[0] < spline.q_range[0] or q_ends[1] > spline.q_range[1]:
        raise NumericsError(
            f"the transmission maps the joint range [{lo:.4g}, {hi:.4g}] rad to PNSA angles [{q_ends[0]:.4g}, {q_ends[1]:.4g}] rad, "
            f"outside the torque map's q range [{spline.q_range[0]:.4g}, {spline.q_range[1]:.4g}] rad"
        )
    if slider.q_m_min < spline.q_m_range[0] or slider.q_m_max > spline.q_m_range[1]:
        raise NumericsError(f"slider range [{slider.q_m_min}, {slider.q_m_max}] exceeds the torque map's q_m range {spline.q_m_range}")
    prob = _Problem(w, dw_dq, tr, slider, exact, spline, load_stiffness, (lo, hi))
    nodes = prob.solve(np.linspace(lo, hi, int(n_points)))
    # the tolerances' torque scale: the PNSA's joint torque over the covered range and slider range
    Q, QM = np.meshgrid(nodes.q_j, np.linspace(slider.q_m_min, slider.q_m_max, 7), indexing="ij")
    scale = abs(tr.n_t) * float(np.max(np.abs(spline.torque(tr.pnsa_angle(Q).ravel(), QM.ravel()))))
    scale = max(scale, np.finfo(float).tiny)
    nodes = _repair_slopes(nodes, tr, scale)

    verified: set[tuple[float, float]] = set()
    for round_ in range(tol.EMU_REFINE_MAX_ROUNDS + 1):
        pend = [i for i in range(nodes.q_j.size - 1) if (nodes.q_j[i], nodes.q_j[i + 1]) not in verified]
        kinks = prob.kinks(nodes, pend)
        if kinks:
            nodes = _repair_slopes(_merge([nodes, *kinks]), tr, scale)
            pend = [i for i in range(nodes.q_j.size - 1) if (nodes.q_j[i], nodes.q_j[i + 1]) not in verified]
        if not pend:
            break
        idx = np.array(pend)
        mid = 0.5 * (nodes.q_j[idx] + nodes.q_j[idx + 1])
        qm_t, _ = _hermite_table(nodes.q_j, nodes.q_m, nodes.s_left, nodes.s_right, mid, slider.q_m_min, slider.q_m_max)
        q_mid = tr.pnsa_angle(mid)
        p_t = exact.evaluate(q_mid, qm_t, _state_interp(nodes.q_j, nodes.state, mid))
        require_converged(p_t, q_mid, qm_t, "checking the schedule table")
        direct = prob.solve(mid, ref=qm_t)
        ok = (abs(tr.n_t) * np.abs(p_t.f_a - direct.f) <= tol.EMU_INTERP_RTOL * scale) & (np.abs(qm_t - direct.q_m) <= tol.EMU_INTERP_QM_ATOL)
        verified.update((float(nodes.q_j[i]), float(nodes.q_j[i + 1])) for i in idx[ok])
        if round_ == tol.EMU_REFINE_MAX_ROUNDS or np.all(ok):
            break
        # a failed interval gets its midpoint (already solved) as a node; both halves are checked next round
        nodes = _repair_slopes(_merge([nodes, direct.take(~ok)]), tr, scale)
    resolved = np.array([(nodes.q_j[i], nodes.q_j[i + 1]) in verified for i in range(nodes.q_j.size - 1)], dtype=bool)
    return _assemble(nodes, prob, scale, resolved)


def _assemble(n: _Nodes, prob: _Problem, scale: float, resolved) -> SpringSchedule:
    tr, slider = prob.tr, prob.slider
    q = tr.pnsa_angle(n.q_j)
    target = np.asarray(prob.w(n.q_j), float)
    st = n.state if n.state.shape[0] else None
    ends = []
    for qm in (np.full(q.size, slider.q_m_min), np.full(q.size, slider.q_m_max), n.band_q_m[:, 0], n.band_q_m[:, 1]):
        p = prob.exact.evaluate(q, qm, st)
        require_converged(p, q, qm, "evaluating the slider band")
        ends.append(tr.joint_torque(p.f_a))
    realised = tr.joint_torque(n.f)
    k_joint = tr.joint_stiffness(-n.f_q)
    band = np.stack([*ends, realised])
    return SpringSchedule(
        q_j=n.q_j, q=q, q_m=n.q_m, slope_left=n.s_left, slope_right=n.s_right, target=target, realised=realised,
        residual=realised - target, reachable=n.reachable, stable=(k_joint + prob.load(n.q_j)) > 0.0, k_joint=k_joint,
        n_roots=n.n_roots, tau_at_q_m_min=ends[0], tau_at_q_m_max=ends[1], band_min=np.min(band, axis=0),
        band_max=np.max(band, axis=0), resolved=resolved, torque_scale=float(scale), state=n.state, transmission=tr, slider=slider,
    )
