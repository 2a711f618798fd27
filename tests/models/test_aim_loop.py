"""The linearised aim loop (models/aim_loop.py): the presets' crossover gains against
the sympy derivation's inertias and |L(j w_c)| = 1, and the loop's stability count
against the roots Newton's method finds (mpmath)."""
from __future__ import annotations

import cmath
import math

import numpy as np
import pytest

import shoulderfire as sf
from dde_reference import loop_roots
from shoulderfire.inputs import control


def _rest_inertias(p):
    """M_theta,theta and M_psi,psi of the derived mass matrix at rest (x = X0, the aim)."""
    import spatial_reference as sref

    q = sref.full_params({k: v for k, v in p.as_dict().items() if k in sref.NAMES})
    m_fn = sref._compiled()[0]
    m = np.array(m_fn(q["X0"], q["theta0"], q["psi0"], 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
                      *(q[n] for n in sref.NAMES)), dtype=float)
    return m[1, 1], m[2, 2]

@pytest.mark.parametrize("model", ["planar", "spatial"])
def test_presets_close_each_axis_at_their_crossover_frequency(model):
    params = sf.MODELS[model]()
    for name in ("trained", "novice"):
        preset = control.CONTROLS[name]
        p = params.with_control(name)
        w, tau = preset.omega_c, preset.tau_c
        assert p.tau_c == tau and p.Tmax_theta == preset.tmax
        # Each axis's inertia at the aim pose from the sympy derivation of the mass matrix
        # (tests/support/spatial_reference.py), not re-typed from the package's formula.
        j_theta, j_psi = _rest_inertias(p)
        axes = [("theta", j_theta, p.C2, p.K2)]
        if model == "spatial":
            axes.append(("psi", j_psi, p.C3, p.K3))
        for axis, j, c, k in axes:
            # |L(j w_c)| = 1 for L = Kp e^{-s tau} / (J s^2 + C s + K): the crossover.
            gain = getattr(p, f"Kp_{axis}") / abs(j * (1j * w) ** 2 + c * 1j * w + k)
            assert gain == pytest.approx(1.0, rel=1e-12)
            margin = math.pi + cmath.phase(cmath.exp(-1j * w * tau) / (j * (1j * w) ** 2 + c * 1j * w + k))
            assert 0.5 < margin < 1.6, (name, axis, margin)
        # The delayed loop of the preset is stable: its 10-round burst ends well.
        res = sf.simulate(p, burst=sf.Burst(rounds=10))
        assert res.success and abs(res.climb_last) < abs(sf.simulate(params, burst=sf.Burst(rounds=10)).climb_last)
    assert params.with_control("passive").as_dict() == {**params.as_dict(), "tau_c": 0.2}

def _rhp_count_by_newton(j, c, k, kp, kd, tau):
    """Right-half-plane roots of the linearised loop (each pair counted twice), found by
    Newton's method from a grid: independent of the package's crossing-delay count."""
    roots = loop_roots(j, c, k, kp, kd, tau, np.linspace(-20.0, 30.0, 11), np.linspace(0.5, 150.0, 31))
    return 2 * sum(r.real > 0 for r in roots)

@pytest.mark.parametrize("seed", range(6))
def test_the_loop_stability_counts_the_right_half_plane_roots(seed):
    from shoulderfire.models.aim_loop import loop_roots_in_rhp

    rng = np.random.default_rng(seed)
    for _ in range(4):
        j, c, k = 2.2, rng.uniform(5, 100), rng.uniform(10, 150)
        kp, kd, tau = rng.uniform(0, 800), rng.uniform(0, 30), rng.uniform(0.05, 0.4)
        assert int(loop_roots_in_rhp(j, c, k, kp, kd, tau)) == _rhp_count_by_newton(j, c, k, kp, kd, tau)
