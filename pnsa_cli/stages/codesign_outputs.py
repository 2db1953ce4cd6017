"""What the codesign stage writes of Table 2's designs (Schmit & Okada 2012, Secs. 2-5): its tables, with every
column's unit by joint type, and its metrics. A helper of stages/codesign.py (the stage module itself stays the
adapter between the spec, the numerics and these outputs)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from pnsa_cli.results import Metric, Table
from pnsa_cli.units import column_unit, cost_unit, mixed, unit
from pnsa_cli.units import per_joint as units_by_joint


def codesign_tables(comp, rs, sweep, constrained, co, windows, task, paper) -> dict[str, Table]:
    robot, ts = rs.robot, rs.task
    ratio = ts.transmission
    types = robot.joint_types
    sprung_types = [t for t, s in zip(types, ts.sprung, strict=True) if s]
    sprung_numbers = [i + 1 for i in range(robot.n) if ts.sprung[i]]
    col = lambda q: column_unit(q, types)  # noqa: E731 (a column over every joint)
    labels = "|".join(dict.fromkeys(r.trajectory for r in comp.results))  # initial|optimal, or given (a recorded motion)
    scol = lambda q: column_unit(q, sprung_types)  # noqa: E731 (a column over the sprung joints)
    traj, springs, nodes, table2 = [], [], [], []
    for r in comp.results:
        n_s = r.t.size
        for i in range(robot.n):
            w_i = r.w[:, i] if r.w.size else np.zeros(n_s)
            traj.append(pd.DataFrame({
                "design": r.design, "trajectory": r.trajectory, "t": r.t, "joint": i + 1, "q": r.q[:, i], "qd": r.qd[:, i],
                "qdd": r.qdd[:, i], "u0": r.u0[:, i], "w": w_i, "u": r.u[:, i], "u_motor": r.u[:, i] / ratio[i],
                "w_motor": w_i / ratio[i], "weight": r.weights,
            }))  # fmt: skip
            if ts.sprung[i]:
                springs.append(pd.DataFrame({
                    "design": r.design, "trajectory": r.trajectory, "joint": i + 1, "q": r.q_profile[i], "w": r.w_profile[i],
                    "stiffness": r.stiffness_profile[i], "w_motor": r.w_profile[i] / ratio[i],
                }))  # fmt: skip
            table2.append(
                {
                    "design": r.design,
                    "trajectory": r.trajectory,
                    "joint": i + 1,
                    "mean_abs_u": float(r.mean_abs_u[i]),
                    "paper_mean_abs_u": np.nan if paper is None else paper[(r.trajectory, r.design)][i],
                    "has_paper_value": paper is not None,
                    "peak_speed": float(r.peak_speed[i]),
                    "peak_abs_u": float(np.max(np.abs(r.u[:, i]))),
                }
            )
        X = np.asarray(r.X, float).reshape(robot.n, -1)
        for i in range(robot.n):
            nodes.append(
                pd.DataFrame(
                    {
                        "design": r.design,
                        "trajectory": r.trajectory,
                        "vector": "X",
                        "joint": i + 1,
                        "index": np.arange(X.shape[1]),
                        "value": X[i],
                    }
                )
            )
        Y = np.asarray(r.Y, float).reshape(robot.n, -1) if np.size(r.Y) else np.zeros((robot.n, 0))
        for i in np.flatnonzero(ts.sprung):  # an unsprung joint has no spring parameters (its y_i = 0)
            nodes.append(
                pd.DataFrame(
                    {
                        "design": r.design,
                        "trajectory": r.trajectory,
                        "vector": "Y",
                        "joint": i + 1,
                        "index": np.arange(Y.shape[1]),
                        "value": Y[i],
                    }
                )
            )
    lam = pd.concat(
        [pd.DataFrame({"lambda": l, "q": sweep.q_profile, "w": sweep.w_profile[k], "stiffness": sweep.stiffness_profile[k],
                       "C11": sweep.C11[k], "curvature": sweep.curvature[k], "joint": sweep.joint + 1})
         for k, l in enumerate(sweep.lambdas)], ignore_index=True,
    )  # fmt: skip
    tables = {
        "trajectory": Table(
            pd.concat(traj, ignore_index=True),
            {
                "design": "none|linear|nonlinear",
                "trajectory": labels,
                "t": "s",
                "joint": "1",
                "q": col("position"),
                "qd": col("velocity"),
                "qdd": col("acceleration"),
                "u0": col("effort"),
                "w": col("effort"),
                "u": col("effort"),
                "u_motor": col("effort_motor"),
                "w_motor": col("effort_motor"),
                "weight": "s",
            },
            "joint trajectories and torques: u0 (12) without springs, w the spring torque, u = u0 - w (13); u_motor and "
            "w_motor at the motor, through robot.transmission (N instead of Nm for a prismatic joint); weight: the sample's "
            "quadrature weight (int f dt = sum weight f over one period)",
            units_by_joint({"q": "position", "qd": "velocity", "qdd": "acceleration", "u0": "effort", "w": "effort", "u": "effort",
                       "u_motor": "effort_motor", "w_motor": "effort_motor"}, types),  # fmt: skip
        ),
        "springs": Table(
            pd.concat(springs, ignore_index=True),
            {
                "design": "none|linear|nonlinear",
                "trajectory": labels,
                "joint": "1",
                "q": scol("position"),
                "w": scol("effort"),
                "stiffness": scol("stiffness"),
                "w_motor": scol("effort_motor"),
            },
            "spring torque profiles w_i(q_i), stiffness -dw/dq and the torque at the motor, of the sprung joints",
            units_by_joint({"q": "position", "w": "effort", "stiffness": "stiffness", "w_motor": "effort_motor"}, sprung_types, sprung_numbers),
        ),
        "nodes": Table(
            pd.concat(nodes, ignore_index=True),
            {
                "design": "",
                "trajectory": "",
                "vector": "X|Y",
                "joint": "1",
                "index": "1",
                "value": f"{col('trajectory_node')} for X; {scol('effort_node') if sprung_types else 'Nm'} for Y",
            },
            "trajectory nodes X (32) and spring nodes Y (25) of each design",
        ),
        "table2": Table(
            pd.DataFrame(table2),
            {
                "design": "",
                "trajectory": "",
                "joint": "1",
                "mean_abs_u": col("effort"),
                "paper_mean_abs_u": col("effort"),
                "has_paper_value": "bool",
                "peak_speed": col("velocity"),
                "peak_abs_u": col("effort"),
            },
            "Table 2: mean |u_i| per design, beside the paper's, and the exact peak joint speed (limits.parquet has its bound)",
            units_by_joint({"mean_abs_u": "effort", "paper_mean_abs_u": "effort", "peak_speed": "velocity", "peak_abs_u": "effort"}, types),
        ),
        "lambda_sweep": Table(
            lam,
            {
                "lambda": unit("curvature_weight", types[sweep.joint]),
                "q": unit("position", types[sweep.joint]),
                "w": unit("effort", types[sweep.joint]),
                "stiffness": unit("stiffness", types[sweep.joint]),
                "C11": cost_unit(types),
                "curvature": unit("curvature", types[sweep.joint]),
                "joint": "1",
            },
            "Fig. 6: the spring of codesign.sweep_joint for several lambda",
        ),
    }
    if constrained is not None:
        versions = [("fixed", constrained)] + ([("co-optimised", co[0])] if co is not None else [])
        tables["constrained_spring"] = Table(
            pd.concat(
                [
                    pd.DataFrame({"trajectory": kind, "q": c.q_profile, "w": c.w_profile, "stiffness": c.stiffness_profile,
                                  "w_unconstrained": c.w_unconstrained})
                    for kind, c in versions
                ],
                ignore_index=True,
            ),  # fmt: skip
            {"trajectory": "fixed|co-optimised", "q": unit("position", types[constrained.joint]), "w": unit("effort", types[constrained.joint]),
             "stiffness": unit("stiffness", types[constrained.joint]), "w_unconstrained": unit("effort", types[constrained.joint])},
            "Fig. 7: spring with stiffness lower bounds, on the unconstrained optimum's trajectory (fixed) and, if asked, "
            "on a trajectory co-optimised with it; w_unconstrained is the unconstrained spring on the same trajectory",
        )
        tables["stiffness_points"] = Table(
            pd.concat(
                [
                    pd.DataFrame(
                        {
                            "trajectory": kind,
                            "q": c.points,
                            "k_min": c.k_min,
                            "stiffness": c.stiffness_at_points,
                            "stiffness_unconstrained": c.unconstrained_stiffness_at_points,
                            "active": c.active,
                            "w": np.interp(c.points, c.q_profile, c.w_profile),
                        }
                    )
                    for kind, c in versions
                ],
                ignore_index=True,
            ),
            {
                "trajectory": "fixed|co-optimised",
                "q": unit("position", types[constrained.joint]),
                "k_min": unit("stiffness", types[constrained.joint]),
                "stiffness": unit("stiffness", types[constrained.joint]),
                "stiffness_unconstrained": unit("stiffness", types[constrained.joint]),
                "active": "bool",
                "w": unit("effort", types[constrained.joint]),
            },
            "Fig. 7: the constrained points, active or not",
        )
    tables["waypoints"] = Table(
        pd.DataFrame({"name": list(ts.waypoint_names), "kind": list(ts.kinds), "t1": ts.t1, "t2": ts.t2,
                      "x": ts.xyz[:, 0], "y": ts.xyz[:, 1], "z": ts.xyz[:, 2]}),
        {"name": "", "kind": "position|pose|joints", "t1": "s", "t2": "s", "x": "m", "y": "m", "z": "m"},
        "Table 1: stop windows; x, y, z the end effector there (the target, or the forward kinematics of joint-space waypoints)",
    )
    tables["limits"] = Table(
        pd.DataFrame(
            {
                "joint": np.arange(1, robot.n + 1),
                "name": list(robot.joint_names),
                "type": list(robot.joint_types),
                "sprung": ts.sprung,
                "q_min": comp.q_min,
                "q_max": comp.q_max,
                "v_max": np.full(robot.n, np.inf) if comp.v_max is None else comp.v_max,
                "v_max_source": ts.v_source,
                "effort_max": ts.effort,
                "effort_source": ts.effort_source,
                "transmission": ratio,
            }
        ),
        {"joint": "1", "name": "", "type": "revolute|continuous|prismatic", "sprung": "bool", "q_min": col("position"),
         "q_max": col("position"), "v_max": col("velocity"), "v_max_source": "urdf|spec|none",
         "effort_max": col("effort"), "effort_source": "urdf|spec", "transmission": "1"},
        "Bounds (3) of the optimised trajectories: joint range (= spring range) and speed, the effort limits and the "
        "motor/joint ratios; v_max (and effort_max) is inf, not NaN, where there is no bound",
        units_by_joint({"q_min": "position", "q_max": "position", "v_max": "velocity", "effort_max": "effort"}, types),
    )  # fmt: skip
    lo, hi = np.asarray(robot.q_lower, float), np.asarray(robot.q_upper, float)
    bounded = np.isfinite(lo) & np.isfinite(hi)
    tables["joint_range"] = Table(
        pd.DataFrame({"joint": np.arange(1, robot.n + 1), "name": list(robot.joint_names), "q_lower": np.where(bounded, lo, np.nan),
                      "q_upper": np.where(bounded, hi, np.nan), "bounded": bounded}),
        {"joint": "1", "name": "", "q_lower": col("position"), "q_upper": col("position"), "bounded": "bool"},
        "the URDF's own joint range, which the joint_range check judges the co-design against (the spring range of "
        "limits.parquet may be narrower or, given in codesign.spring_range, wider); a continuous joint is unbounded (NaN)",
        units_by_joint({"q_lower": "position", "q_upper": "position"}, types),
    )  # fmt: skip
    paths = []
    for r in comp.results:
        xyz = robot.forward_kinematics(r.q)
        paths.append(
            pd.DataFrame({"design": r.design, "trajectory": r.trajectory, "t": r.t, "x": xyz[:, 0], "y": xyz[:, 1], "z": xyz[:, 2]})
        )
    tables["path"] = Table(
        pd.concat(paths, ignore_index=True),
        {"design": "", "trajectory": "", "t": "s", "x": "m", "y": "m", "z": "m"},
        "end-effector path (Fig. 4)",
    )
    return tables


def _stop_violation(r, robot, windows) -> float:
    worst = 0.0
    for w in windows:
        inside = (r.t >= w.t1 - 1e-12) & (r.t <= w.t2 + 1e-12)
        if not inside.any():
            continue
        target = robot.forward_kinematics(w.q_bar[None, :])[0]
        xyz = robot.forward_kinematics(r.q[inside])
        worst = max(worst, float(np.max(np.linalg.norm(xyz - target, axis=1))))
    return worst


def _peak_speed_metrics(name: str, peak_speed: np.ndarray, types, what: str) -> list[Metric]:
    """Largest joint speed of a trajectory, peak_speed_<name> in its joints' unit; on a robot with both kinds of
    joints, over the rotary joints [rad/s], and peak_linear_speed_<name> over the prismatic ones [m/s]: a speed
    in rad/s is never compared with one in m/s."""
    if not mixed(types):
        return [Metric(f"peak_speed_{name}", float(np.max(peak_speed)), unit("velocity", types[0]), f"largest |qd_i(t)| of {what}")]
    out = []
    for metric, joint_unit, which in ((f"peak_speed_{name}", "rad/s", "revolute"), (f"peak_linear_speed_{name}", "m/s", "prismatic")):
        sel = [i for i, t in enumerate(types) if unit("velocity", t) == joint_unit]
        out.append(Metric(metric, float(np.max(peak_speed[sel])), joint_unit, f"largest |qd_i(t)| of {what} over its {which} joints"))
    return out


def codesign_metrics(comp, robot, windows, task, constrained, co, label: str = "optimal") -> list[Metric]:
    """The metrics of Table 2's designs; label: the co-design's trajectory (optimal, or given for a recorded motion)."""
    metrics = []
    base = "initial" if label == "optimal" else label  # the no-spring design the saving is counted from
    types = robot.joint_types
    c_unit = cost_unit(types)
    for r in comp.results:
        metrics.append(Metric(f"cost_{r.design}_{r.trajectory}", r.C11, c_unit, "C of (11), without the penalty"))
        for i in range(robot.n):
            metrics.append(Metric(f"mean_abs_u{i + 1}_{r.design}_{r.trajectory}", float(r.mean_abs_u[i]), unit("effort", types[i]),
                                  "(1/T) int |u_i| dt"))
        if r.trajectory == "optimal":
            metrics.append(Metric(f"multistart_spread_{r.design}", r.spread, c_unit, "max - min final cost over the starts"))
            metrics.append(Metric(f"multistart_abandoned_{r.design}", float(r.abandoned), "1",
                                  "starts given up: they could not reach the best start's cost at their rate of decrease"))
            metrics.append(Metric(f"converged_{r.design}", float(r.converged), "bool", "SQP reported success"))
        if r.trajectory == label:
            metrics += _peak_speed_metrics(r.design, r.peak_speed, types, "the optimum" if label == "optimal" else "the given motion")
            if comp.v_max is not None:
                use = float(np.max(r.peak_speed / comp.v_max))
                metrics.append(Metric(f"speed_limit_use_{r.design}", use, "1", "max_i peak |qd_i| / its velocity limit (3); 1 = at the limit"))
    if windows:
        metrics.append(
            Metric(
                "max_stop_violation",
                max(_stop_violation(r, robot, windows) for r in comp.results),
                "m",
                "largest end-effector distance from a waypoint inside its window",
            )
        )
    metrics.append(
        Metric(
            f"saving_nonlinear_{label}",
            1 - comp.get(label, "nonlinear").C11 / comp.get(base, "none").C11,
            "1",
            "relative cost saving of the co-designed nonlinear spring" + ("" if label == "optimal" else " on the given motion"),
        )
    )
    if constrained is not None:
        metrics += _constrained_metrics(constrained, "fixed", "on the fixed trajectory", types)
    if co is not None:
        c, opt = co
        metrics += _constrained_metrics(c, "cooptimised", "trajectory co-optimised", types)
        for i in range(robot.n):
            metrics.append(Metric(f"mean_abs_u{i + 1}_constrained_cooptimised", float(c.mean_abs_u[i]), unit("effort", types[i]),
                                  "(1/T) int |u_i| dt"))
        metrics.append(Metric("converged_constrained_cooptimised", float(opt.converged), "bool", "SQP reported success"))
        metrics += _peak_speed_metrics("constrained_cooptimised", opt.peak_speed, types, "that trajectory")
        if comp.v_max is not None:
            metrics.append(
                Metric(
                    "speed_limit_use_constrained_cooptimised", float(np.max(opt.peak_speed / comp.v_max)), "1", "max_i peak |qd_i| / its limit (3)"
                )
            )
    return metrics


def _constrained_metrics(c, kind: str, where: str, types) -> list[Metric]:
    """Metrics of one Fig. 7 spring (kind: fixed | cooptimised); the fixed one keeps the paper's names."""
    tail = "" if kind == "fixed" else "_cooptimised"
    return [
        Metric(f"active_stiffness_constraints{tail}", float(np.sum(c.active)), "1", f"Fig. 7: active bounds, {where}"),
        Metric(
            f"constrained_min_stiffness_margin{tail}",
            float(np.min(c.stiffness_at_points - c.k_min)),
            unit("stiffness", types[c.joint]),
            f"smallest stiffness minus bound at the points (>= 0), {where}",
        ),
        Metric(f"cost_constrained_{kind}", c.C11, cost_unit(types), f"C of (11) with the Fig. 7 spring, {where}"),
        Metric(f"objective_constrained_{kind}", c.C, cost_unit(types), f"C of (60) with the curvature penalty, {where}"),
    ]
