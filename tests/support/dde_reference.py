"""An independent solution of the delayed aim control (MODEL.md "The shooter's active
control") by the method of steps on scipy's dense output, for the tests.

It shares no code with the core: the equations are the independent references'
(``reference_model`` for the planar model, the sympy derivation of
``spatial_reference`` for the spatial one, which with e = 0 is the planar model with a
device), the torques are added to Q_theta and Q_psi here, and the delay is handled the
textbook way: the interval is cut at every pulse edge and muzzle exit, at each of those
plus tau_c, and at every multiple of tau_c, so that on every piece the delayed state lies
in pieces already solved, read from their DOP853 dense output.
"""
from __future__ import annotations

import bisect
import math

import mpmath
import numpy as np
from scipy.integrate import solve_ivp

from reference_model import PAPER, pulse_pieces, rhs_factory
from spatial_reference import NAMES, _compiled, full_params


def _torque(kp, kd, tmax, dev, rate):
    return -float(np.clip(kp * dev + kd * rate, -tmax, tmax))


class History:
    """The solved pieces: y(t) for any t solved so far (the rest state before 0)."""

    def __init__(self, rest):
        self.rest = np.asarray(rest, float)
        self.t0, self.sols = [], []

    def add(self, sol):
        self.t0.append(sol.t[0])
        self.sols.append(sol)

    def __call__(self, t):
        if t <= 0.0:
            return self.rest
        i = max(bisect.bisect_right(self.t0, t) - 1, 0)
        return self.sols[i].sol(t)


def cuts(burst_edges, tau, t_end):
    """Every time the method of steps must stop at (s)."""
    pts = {0.0, t_end}
    for e in burst_edges:
        for t in (e, e + tau):
            if 0.0 < t < t_end:
                pts.add(t)
    k = 1
    while k * tau < t_end:
        pts.add(k * tau)
        k += 1
    out = sorted(pts)
    # Merge points closer than rounding (a delay that is a multiple of the period).
    return [t for i, t in enumerate(out) if i == 0 or t - out[i - 1] > 1e-12]


def solve(model, params, *, rounds=3, rate_rpm=600.0, impulse=6.0, duration=3e-3, barrel_time=1e-3,
          shape="half-sine", gravity="compensated", t_end=0.3, rtol=1e-12, atol=1e-14, t_eval=None):
    """y(t_end), each shot's bore (h, v) at muzzle exit, and y at ``t_eval`` (rows as
    the core's samples), for ``model`` "planar" or "spatial" with the control fields of
    ``params`` (a dict; a device's eta, kappa_v, kappa_h in it act on the jet)."""
    edges, force = pulse_pieces(shape, impulse, duration, barrel_time)
    period = 60.0 / rate_rpm
    exits = [k * period + barrel_time for k in range(rounds)]
    burst_edges = sorted({*exits, *(k * period + e for k in range(rounds) for e in edges)})
    tau = params["tau_c"]
    pitch = (params.get("Kp_theta", 0.0), params.get("Kd_theta", 0.0), params.get("Tmax_theta", math.inf))
    yaw = (params.get("Kp_psi", 0.0), params.get("Kd_psi", 0.0), params.get("Tmax_psi", math.inf))
    if model == "planar" and not any(params.get(k, 0.0) for k in ("eta", "kappa_v", "kappa_h")):
        p = {**PAPER, **{k: v for k, v in params.items() if k in PAPER}}
        rhs0, _ = rhs_factory(p, gravity)
        a22_rest = p["IA"] + p["IB"] + p["MB"] * (p["L0"] ** 2 + p["delta0"] ** 2)
        th0 = p["theta0"]
        y0 = [p["X0"], th0, 0.0, 0.0]

        def accel(t, y, f, jet, hist):
            d = hist(t - tau)
            torque = _torque(*pitch, d[1] - th0, d[3])
            xd, thd, xdd, thdd = rhs0(t, y, f)
            # M^{-1} [0, T] added to the passive accelerations (M = [[MA, -MA d], [-MA d, a22]]).
            m = np.array([[p["MA"], -p["MA"] * p["delta"]],
                          [-p["MA"] * p["delta"], a22_rest + p["MA"] * (y[0] ** 2 + p["delta"] ** 2)]])
            extra = np.linalg.solve(m, [0.0, torque])
            return [xd, thd, xdd + extra[0], thdd + extra[1]]
        n_q = 2
    else:
        sp = {**params}
        if model == "planar":
            sp["e"] = 0.0
        p = full_params({k: v for k, v in sp.items() if k in NAMES or k in ("eta", "kappa_v", "kappa_h")}, gravity)
        m_fn, f_fn = _compiled()[:2]
        th0, ps0 = p["theta0"], p["psi0"]
        y0 = [p["X0"], th0, ps0, 0.0, 0.0, 0.0]

        def accel(t, y, f, jet, hist):
            d = hist(t - tau)
            tq = [0.0, _torque(*pitch, d[1] - th0, d[4])]
            tq.append(_torque(*yaw, d[2] - ps0, d[5]) if model == "spatial" else 0.0)
            axial, kv, kh = (1.0 - p["eta"], p["kappa_v"], p["kappa_h"]) if jet else (1.0, 0.0, 0.0)
            args = [*y, axial * f, kv * f, kh * f, *(p[n] for n in NAMES)]
            m = np.array(m_fn(*args), dtype=float)
            rhs = np.array(f_fn(*args), dtype=float).ravel() + tq
            return np.concatenate([y[3:], np.linalg.solve(m, rhs)])
        n_q = 3
    hist = History(y0)
    y = np.array(y0, float)
    shots = []
    pts = cuts(burst_edges, tau, t_end)
    for a, b in zip(pts[:-1], pts[1:]):
        mid = 0.5 * (a + b)
        k = int(mid // period)
        on = k < rounds and mid - k * period < edges[-1]
        jet = on and mid - k * period > barrel_time

        def rhs(t, yy, k=k, on=on, jet=jet):
            f = force(t - k * period) if on else 0.0
            return accel(t, yy, f, jet, hist)

        sol = solve_ivp(rhs, (a, b), y, method="DOP853", rtol=rtol, atol=atol, dense_output=True)
        assert sol.success, sol.message
        hist.add(sol)
        y = sol.y[:, -1]
        for e in exits:
            if abs(b - e) < 1e-12:
                shots.append(y[1] - th0)
    samples = None if t_eval is None else np.array([hist(t) for t in t_eval]).T
    if model == "planar" and n_q == 3:  # the planar model as the spatial one with e = 0: drop psi
        keep = [0, 1, 3, 4]
        y, samples = y[keep], (None if samples is None else samples[keep])
    return y, np.array(shots), samples


def loop_roots(j, c, k, kp, kd, tau, sigmas, omegas):
    """The distinct roots with Im s > 0 of J s^2 + C s + K + (Kp + Kd s) e^{-s tau} = 0 (the
    linearised single-axis delayed loop), by Newton's method (mpmath) from a grid of
    starting points."""
    def f(s):
        return j * s * s + c * s + k + (kp + kd * s) * mpmath.exp(-s * tau)
    roots = []
    for sigma in sigmas:
        for omega in omegas:
            try:
                r = complex(mpmath.findroot(f, mpmath.mpc(sigma, omega)))
            except (ZeroDivisionError, ValueError):
                continue
            if abs(complex(f(r))) < 1e-9 and r.imag > 0.01 and all(abs(r - q) > 1e-6 for q in roots):
                roots.append(r)
    return roots
