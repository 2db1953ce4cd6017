"""Calibration recovers known geometry from synthetic targets; the datasheet's numbers are consistent."""

import numpy as np
import pytest

from pnsa_cli.mechanisms import closed_form as cf
from pnsa_cli.mechanisms.calibration import TARGETS, Target, Unknown, calibrate, evaluate_targets
from pnsa_cli.mechanisms.composite import CompositeModel
from pnsa_cli.mechanisms.datasheet import datasheet

PARAMS = dict(L0=0.077, E=200e9, I=11.6e-12, k_e=1360.0, F_e0=70.0, a=0.03, e=0.02, R=0.016, r=0.006, k_c=21900.0)
UNK = [Unknown("a", 0.005, 0.2, 0.05), Unknown("e", 0.0, 1.0, 0.1)]


@pytest.mark.parametrize("model", ["analytic", pytest.param("exact", marks=pytest.mark.slow)])
def test_recovers_known_geometry_from_synthetic_targets(model):
    truth = dict(PARAMS, a=0.035, e=0.06)
    names = ["k_a_origin_qm_zero", "q_m0"]
    synth = evaluate_targets(truth, [Target(n, 0.0) for n in names], model)
    targets = [Target(r.name, r.achieved, 1.0) for r in synth]
    res = calibrate(PARAMS, UNK, targets, model=model)
    assert res.values["a"] == pytest.approx(0.035, rel=1e-5)
    assert res.values["e"] == pytest.approx(0.06, rel=1e-4)
    assert res.targets_met and res.plausible and res.feasible
    assert all(abs(t.residual) < 1e-7 for t in res.targets)


def test_paper_targets_need_implausible_lever_analytic():
    # C.5 k_a(0,0) = -1.9 and q_m0 = 0.6 together: the closed forms need e ~ 0.5 m (brief, C.3)
    res = calibrate(PARAMS, UNK, [Target("k_a_origin_qm_zero", -1.9), Target("q_m0", 0.6)], model="analytic")
    assert res.targets_met
    assert res.values["e"] == pytest.approx(0.50, abs=0.01)
    assert not res.plausible and not res.feasible
    # independent check of the fit with the closed forms themselves
    p = cf.LeafParams(**{k: dict(PARAMS, **res.values)[k] for k in ("L0", "E", "I", "k_e", "F_e0", "a", "e")})
    c = cf.CamParams(R=0.016, r=0.006, k_c=21900.0)
    assert float(cf.k_a0(0.0, p, c)) == pytest.approx(-1.9, rel=1e-6)
    assert cf.q_m0(p, c) == pytest.approx(0.6, rel=1e-6)


def test_registry_and_bad_names():
    assert {"k_a_origin_qm_zero", "q_m0", "stiffness_log_slope", "q_eq_at_qm_zero", "lever_size"} <= set(TARGETS)
    with pytest.raises(ValueError):
        calibrate(PARAMS, UNK, [Target("nope", 1.0)])
    with pytest.raises(ValueError):
        calibrate(PARAMS, [Unknown("a", 0.1, 0.0, 0.05)], [Target("q_m0", 0.6)])
    # log-slope of the analytic stiffness: (23) alone gives about -3 for small e
    r = evaluate_targets(dict(PARAMS, e=0.0, F_e0=0.0), [Target("stiffness_log_slope", -3.0)])[0]
    k = cf.k_I1(np.linspace(0.6, 0.9, 7), cf.LeafParams(0.077, 200e9, 11.6e-12, 1360.0, 0.0, 0.03, 0.0)) + cf.k_II1(
        cf.CamParams(0.016, 0.006, 21900.0)
    )
    assert np.all(k > 0) and r.achieved < -3.0  # the negative cam term steepens the power law


@pytest.mark.slow
def test_datasheet_consistency():
    p = cf.LeafParams(0.077, 200e9, 11.6e-12, 1360.0, 70.0, 0.03, 0.02)
    c = cf.CamParams(0.016, 0.006, 21900.0)
    ds = datasheet(p, c, q_m_max=0.9, settings=(0.0, 0.9), q_max=0.6, n_q=25, n_qm=5)
    assert ds.motor_force_at_origin_max < 1e-12  # C.6
    assert ds.slope_error_negative < 1e-12  # cam slope is exactly (27)
    assert 0.03 < ds.slope_error_positive < 0.1  # tension stiffening omitted by (23)
    assert ds.k_II1 == pytest.approx(cf.k_II1(c))
    assert ds.k_total_min == pytest.approx(float(CompositeModel(p, c).k_a_origin(0.0)[0]))
    assert ds.k_origin_min < 0 < ds.k_origin_max
    assert ds.q_m0_analytic == pytest.approx(cf.q_m0(p, c))
    assert ds.q_m0_exact < ds.q_m0_analytic
    assert ds.deflection_range == (-0.6, 0.6)
    assert ds.max_hold_force > 1.0 and ds.max_torque > 0
    np.testing.assert_allclose(ds.torque[:, 12], 0.0, atol=1e-9)
