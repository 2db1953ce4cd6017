"""Torque maps shared by the dynamics tests, built from the lead's closed forms and the minimal PNSA."""

import numpy as np
import pytest

from pnsa_cli.dynamics.models import TorqueMap
from pnsa_cli.mechanisms import actuators
from pnsa_cli.mechanisms.closed_form import CamParams, LeafParams, f_I, f_II

# Prototype values of Figs. 5 and 6 (Braun 2018), as given in the brief.
LEAF = LeafParams(L0=0.077, I=11.6e-12, E=200e9, k_e=1360.0, F_e0=70.0, a=0.03, e=0.02)
CAM = CamParams(R=0.016, r=0.006, k_c=21900.0)

# A softening minimal PNSA in physical units [Nm/rad], bifurcating at q_m0 = 0.6 like the prototype
# experiment (Sec. V-B, equilibrium mode for q_m in [0, 0.6]) with q*(0) = 1.05 rad (~60 deg, Fig. 8).
K0, K1 = -30.0, 50.0
K3 = K0 / 1.05**2


def closed_form_torque(q, q_m):
    """f_a = f_I + f_II, (22) + (26), prototype values [Nm]."""
    return f_I(q, q_m, LEAF) + f_II(q, CAM)


@pytest.fixture(scope="session")
def closed_form_map():
    q = np.linspace(-0.4, 0.4, 41)
    q_m = np.linspace(0.4, 0.95, 45)
    # synthetic Eshelby-like slider force ~ q^2 (F_m of (21) grows with the squared bending moment)
    return TorqueMap.from_function(closed_form_torque, q, q_m, motor_force=lambda Q, QM: 400.0 * Q**2)


@pytest.fixture(scope="session")
def minimal_map():
    q = np.linspace(-1.6, 1.6, 81)
    q_m = np.linspace(0.0, 1.0, 41)
    return TorqueMap.from_function(
        lambda Q, QM: actuators.pnsa_minimal_force(Q, QM, K0, K1, K3),
        q,
        q_m,
        motor_force=lambda Q, QM: 30.0 * Q**2,
    )
