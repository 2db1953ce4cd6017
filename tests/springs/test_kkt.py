"""Active-set enumeration (76)-(88) checked against hand-solvable QPs and the full KKT linear system."""

import numpy as np
import pytest
import scipy.linalg

from pnsa_cli.errors import NumericsError
from pnsa_cli.springs.kkt import enumerate_active_sets


def test_two_variable_qp_by_hand():
    # min 1/2 |Y|^2 - Z^T Y with Z = (2, 0) s.t. Y_0 <= 1 and Y_0 + Y_1 <= 5:
    # by hand Y* = (1, 0), eta = (1, 0) (stationarity Y - Z + eta_0 e_0 = 0), cost increase
    # C(Y*) - C(Z) = (-2 + 1/2) - (-2) = 1/2.
    K = np.eye(2)
    Z = np.array([2.0, 0.0])
    A = np.array([[1.0, 0.0], [1.0, 1.0]])
    b = np.array([1.0, 5.0])
    calls = []
    r = enumerate_active_sets(K, Z, A, b, progress=lambda d, t: calls.append((d, t)))
    np.testing.assert_allclose(r.Y, [1.0, 0.0], atol=1e-14)
    np.testing.assert_allclose(r.multipliers, [1.0, 0.0], atol=1e-14)
    assert list(r.active_set) == [True, False] and list(r.active_mask) == [True, False]
    np.testing.assert_allclose(r.cost_increase, 0.5, rtol=1e-14)
    assert r.n_combinations == 4 and r.n_accepted == 1 and calls[-1] == (4, 4)


def test_formulas_84_88_against_full_kkt_system():
    # For the accepted active set, (84)-(85) must solve [[H, Th_a], [Th_a^T, 0]] [Y; eta] = [Z; -D_a]
    # (the system (80)-(81) written out), and (88) (with Zc^T, see docs) must equal C(Y*) - C(Y_free).
    rng = np.random.default_rng(7)
    n, m = 8, 5
    M = rng.normal(size=(20, n))
    K = M.T @ M
    G = 0.1 * np.diag(rng.uniform(0, 1, n))
    Z = rng.normal(size=n) * 3
    A = rng.normal(size=(m, n))
    b = rng.normal(size=m) * 0.1
    r = enumerate_active_sets(K, Z, A, b, G)
    S = r.active_set
    assert S.any() and not S.all()
    H = K + G
    Ta = A[S].T
    kkt = np.block([[H, Ta], [Ta.T, np.zeros((S.sum(), S.sum()))]])
    sol = np.linalg.solve(kkt, np.concatenate([Z, b[S]]))
    np.testing.assert_allclose(r.Y, sol[:n], rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(r.multipliers[S], sol[n:], rtol=1e-9)

    def C(Y):
        return -Z @ Y + 0.5 * Y @ H @ Y  # (60) without C0

    Y_free = scipy.linalg.solve(H, Z)
    np.testing.assert_allclose(r.cost_increase, C(r.Y) - C(Y_free), rtol=1e-10)
    # it is the constrained minimum: no feasible random perturbation does better
    for _ in range(200):
        Yp = r.Y + 1e-2 * rng.normal(size=n)
        if np.all(A @ Yp <= b):
            assert C(Yp) >= C(r.Y) - 1e-12


def test_fixed_parameter_constraint_is_infeasible():
    K = np.eye(3)
    Z = np.array([1.0, 1.0, 1.0])
    A = np.array([[0.0, 0.0, 1.0]])
    with pytest.raises(NumericsError):
        enumerate_active_sets(K, Z, A, [-1.0], free=[0, 1])
    r = enumerate_active_sets(K, Z, np.array([[1.0, 0.0, 0.0]]), [0.5], free=[0, 1])
    np.testing.assert_allclose(r.Y, [0.5, 1.0, 0.0])
    with pytest.raises(ValueError, match="refused"):
        enumerate_active_sets(K, Z, np.ones((25, 3)), np.ones(25))
    with pytest.raises(NumericsError, match="positive definite"):
        enumerate_active_sets(np.zeros((3, 3)), Z, A, [1.0])
