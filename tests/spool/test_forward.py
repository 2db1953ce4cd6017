"""Forward cable geometry on polygons: hand-solved polygons, agreement with the synthesis, failures."""

from __future__ import annotations

import numpy as np
import pytest

from pnsa_cli.errors import NumericsError
from pnsa_cli.spool.forward import forward_design, forward_spool
from pnsa_cli.spool.synthesis import LinearSpring, synthesize_spool


def test_square_tangent_arm_and_wound_length_by_hand():
    # Square of half-side a, anchor A = (d, 0), phi = 0: seen from A the most clockwise vertex on the
    # y > 0 side is (a, a); arm = |OA x AV| / |AV| = d a / sqrt((d - a)^2 + a^2). The clamp at (-a, a)
    # leaves one edge (length 2a) wound counter-clockwise from (a, a).
    a, d = 0.02, 0.1
    x = np.array([a, -a, -a, a])
    y = np.array([a, a, -a, -a])
    spring = LinearSpring(0.0, 10.0, d)
    f = forward_spool(x, y, spring, np.array([0.0]), phi_ref=0.0, clamp_index=1, joint="j")
    ell = np.hypot(d - a, a)
    assert f.contact_index[0] == 0
    assert f.tangent_length[0] == pytest.approx(ell, rel=1e-15)
    assert f.moment_arm[0] == pytest.approx(d * a / ell, rel=1e-15)
    assert f.wound_length[0] == pytest.approx(2 * a, rel=1e-15)
    assert f.torque[0] == pytest.approx(10.0 * d * a / ell, rel=1e-15)


def test_polygon_circle_with_constant_force_spring_bounds_the_arm():
    # Regular M-gon inscribed in radius R: the tangent from A through a vertex has an arm between
    # R cos(pi / M) (the edge's distance) and R, so the torque of a constant force F_0 lies in
    # [F_0 R cos(pi/M), F_0 R]; the energy derivative equals it (dL/dphi = arm for a vertex contact).
    R, M, F_0 = 0.03, 64, 20.0
    t = np.linspace(0.0, 2 * np.pi, M, endpoint=False)
    phi = np.linspace(0.0, 2.0, 97)
    f = forward_spool(R * np.cos(t), R * np.sin(t), LinearSpring(0.0, F_0, 0.15), phi, phi_ref=0.0,
                      clamp_index=M // 2, joint="j")
    assert np.all(f.torque <= F_0 * R * (1 + 1e-15))
    assert np.all(f.torque >= F_0 * R * np.cos(np.pi / M) * (1 - 1e-15))
    assert np.max(np.abs(f.torque_energy - f.torque)) < 1e-6 * F_0 * R


def test_forward_reproduces_the_synthesised_spool():
    # Synthesis (S2)-(S8) and forward polygon geometry share no formula: elongation, force and torque
    # of the cut polygon must match the design within the polygon's discretisation error.
    phi = np.linspace(-1.0, 1.0, 201)
    tau = 1.0 + 0.4 * np.sin(1.5 * phi) + 0.2 * phi
    s = synthesize_spool(phi, tau, LinearSpring(300.0, 40.0, 0.15), joint="j")
    f = forward_design(s)
    peak = float(np.max(tau))
    assert np.max(np.abs(f.torque - s.tau)) / peak < 1e-5
    assert np.max(np.abs(f.torque_energy - f.torque)) / peak < 1e-5
    assert np.max(np.abs(f.elongation - s.elongation)) < 1e-6 * s.max_radius
    assert np.array_equal(f.contact_index, np.arange(s.phi.size)[::-1])  # the cable walks the arc
    assert np.all(f.taut)


def test_forward_error_shrinks_quadratically_with_resolution():
    # the polygon's chords deviate from the envelope by O(h^2): halving h quarters the worst torque
    # error over a dense set of angles between the vertices (measured: 2.0e-5, 5.0e-6, 1.2e-6 Nm)
    phi = np.linspace(-1.0, 1.0, 201)

    def target(p):
        return 1.0 + 0.4 * np.sin(1.5 * p) + 0.2 * p

    q = np.linspace(-0.9, 0.9, 1001)
    errs = []
    for n in (181, 361, 721):
        s = synthesize_spool(phi, target(phi), LinearSpring(300.0, 40.0, 0.15), joint="j", n_points=n)
        errs.append(np.max(np.abs(forward_design(s, q).torque - target(q))))
    assert 3.5 < errs[0] / errs[1] < 4.5
    assert 3.5 < errs[1] / errs[2] < 4.5


def test_concave_polygon_is_refused_naming_the_joint():
    x = np.array([0.02, 0.0, -0.02, -0.02, 0.005, 0.02])
    y = np.array([0.02, 0.005, 0.02, -0.02, -0.01, -0.02])
    with pytest.raises(NumericsError, match=r"joint 'knee' is not convex at vertex 1"):
        forward_spool(x, y, LinearSpring(10.0, 5.0, 0.1), np.array([0.0]), phi_ref=0.0, clamp_index=0, joint="knee")


def test_clockwise_polygon_and_enclosed_anchor_are_refused():
    t = np.linspace(0.0, 2 * np.pi, 32, endpoint=False)
    x, y = 0.03 * np.cos(t), 0.03 * np.sin(t)
    spring = LinearSpring(10.0, 5.0, 0.1)
    with pytest.raises(NumericsError, match="not counter-clockwise"):
        forward_spool(x[::-1], y[::-1], spring, np.array([0.0]), phi_ref=0.0, clamp_index=0, joint="j")
    with pytest.raises(NumericsError, match="anchor of joint 'j' lies within"):
        forward_spool(x, y, LinearSpring(10.0, 5.0, 0.02), np.array([0.0]), phi_ref=0.0, clamp_index=0, joint="j")


def test_progress_callback_reports_every_pass():
    t = np.linspace(0.0, 2 * np.pi, 32, endpoint=False)
    calls = []
    forward_spool(0.03 * np.cos(t), 0.03 * np.sin(t), LinearSpring(10.0, 5.0, 0.1), np.linspace(0, 1, 5),
                  phi_ref=0.0, clamp_index=0, joint="j", progress=lambda d, n: calls.append((d, n)))
    assert calls == [(1, 3), (2, 3), (3, 3)]
