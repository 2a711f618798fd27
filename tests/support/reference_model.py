"""Independent reference implementation of MODEL.md in plain numpy/scipy.

Used only by the tests and the benchmark script: it shares no code with the
Rust core, so agreement between the two is evidence, not tautology.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

PAPER = dict(
    MA=4.5, MB=7.5, IA=0.2056, IB=0.6349, K1=2000.0, K2=0.96 * 180 / math.pi,
    C1=300.0, C2=1.13 * 180 / math.pi, L0=0.4, delta0=0.02, X0=0.205,
    delta=0.02, delta_p=0.02, theta0=0.0, g=9.81,
)


def pulse_pieces(shape, impulse, duration, barrel_time=1e-3, table=None):
    """Return (edges, force(u)) for one shot: edges are the smooth-piece limits in u."""
    J, tau = impulse, duration
    if shape == "rectangular":
        return [0.0, tau], lambda u: J / tau
    if shape == "half-sine":
        return [0.0, tau], lambda u: math.pi * J / (2 * tau) * math.sin(math.pi * u / tau)
    if shape == "triangular":
        return [0.0, tau / 2, tau], lambda u: 2 * J / tau * (1 - abs(2 * u / tau - 1))
    if shape == "bore-exp":
        tb = barrel_time
        b = (tau - tb) / 5
        integral = 2 * tb / math.pi + b * (1 - math.exp(-(tau - tb) / b))
        Fg = J / integral

        def f(u):
            if u < tb:
                return Fg * math.sin(math.pi * u / (2 * tb))
            return Fg * math.exp(-(u - tb) / b)
        return [0.0, tb, tau], f
    if shape == "tabulated":
        tt, ff = (np.asarray(a, float) for a in table)
        scale_t = tau / tt[-1]
        scale_f = J / (np.trapezoid(ff, tt) * scale_t)
        knots = list(tt * scale_t)
        edges = ([0.0] if knots[0] > 0 else []) + knots
        return edges, lambda u: scale_f * float(np.interp(u / scale_t, tt, ff, left=0.0, right=0.0))
    raise ValueError(shape)


def rhs_factory(p, gravity="compensated"):
    MA, MB, IA, IB = p["MA"], p["MB"], p["IA"], p["IB"]
    K1, K2, C1, C2 = p["K1"], p["K2"], p["C1"], p["C2"]
    L0, d0, X0, d, dp, th0 = p["L0"], p["delta0"], p["X0"], p["delta"], p["delta_p"], p["theta0"]
    g = 0.0 if gravity == "off" else p["g"]
    if gravity == "compensated":
        Px = MA * g * math.sin(th0)
        Pt = MB * g * (L0 * math.cos(th0) - d0 * math.sin(th0)) + MA * g * (X0 * math.cos(th0) - d * math.sin(th0))
    else:
        Px = Pt = 0.0

    def rhs(t, y, F):
        x, th, xd, thd = y
        s, c = math.sin(th), math.cos(th)
        a11, a12 = MA, -MA * d
        a22 = IA + IB + MA * (x * x + d * d) + MB * (L0 * L0 + d0 * d0)
        f1 = -F - C1 * xd + MA * x * thd ** 2 - K1 * (x - X0) - MA * g * s + Px
        f2 = (F * dp - C2 * thd - 2 * MA * x * xd * thd - K2 * (th - th0)
              - MB * g * (L0 * c - d0 * s) - MA * g * (x * c - d * s) + Pt)
        M = np.array([[a11, a12], [a12, a22]])
        acc = np.linalg.solve(M, [f1, f2])
        return [xd, thd, acc[0], acc[1]]

    def energy(y):
        x, th, xd, thd = y
        a22 = IA + IB + MA * (x * x + d * d) + MB * (L0 * L0 + d0 * d0)
        T = 0.5 * (a22 * thd ** 2 + MA * xd ** 2 - 2 * MA * d * xd * thd)
        V = (0.5 * K2 * (th - th0) ** 2 + 0.5 * K1 * (x - X0) ** 2
             + MB * g * (L0 * math.sin(th) + d0 * math.cos(th))
             + MA * g * (x * math.sin(th) + d * math.cos(th)) - Px * x - Pt * th)
        return T + V

    return rhs, energy


def solve_reference(params=None, shape="half-sine", rounds=3, rate_rpm=600.0, impulse=6.0,
                    duration=3e-3, barrel_time=1e-3, table=None, t_end=0.3,
                    gravity="compensated", rtol=1e-12, atol=1e-14, method="DOP853",
                    dense=False):
    """Solve segment by segment between pulse edges; return (t_end state, sol pieces)."""
    p = dict(PAPER)
    p.update(params or {})
    rhs, _ = rhs_factory(p, gravity)
    edges, force = pulse_pieces(shape, impulse, duration, barrel_time, table)
    period = 60.0 / rate_rpm
    # Segments: (t0, t1, F-function) with the force of the smooth piece between them.
    cuts = {0.0, t_end}
    for k in range(rounds):
        for e in edges:
            te = k * period + e
            if te < t_end:
                cuts.add(te)
    cuts = sorted(cuts)
    y = np.array([p["X0"], p["theta0"], 0.0, 0.0])
    pieces = []
    for a, b in zip(cuts[:-1], cuts[1:]):
        mid = 0.5 * (a + b)
        k = int(mid // period)
        u_mid = mid - k * period
        if k < rounds and u_mid < edges[-1]:
            def F(t, k=k):
                return force(t - k * period)
        else:
            def F(t):
                return 0.0
        sol = solve_ivp(lambda t, yy: rhs(t, yy, F(t)), (a, b), y, method=method,
                        rtol=rtol, atol=atol, dense_output=dense)
        if not sol.success:
            raise RuntimeError(sol.message)
        y = sol.y[:, -1]
        pieces.append(sol)
    return y, pieces


if __name__ == "__main__":
    y, pieces = solve_reference(dense=True)
    print("theta(0.3)", y[1])
    ts = np.linspace(0, 0.3, 300001)
    xs = []
    for sol in pieces:
        m = (ts >= sol.t[0]) & (ts <= sol.t[-1])
        xs.append(sol.sol(ts[m]))
    Y = np.concatenate(xs, axis=1)
    print("min x-X0 mm", (Y[0] - 0.205).min() * 1e3, "min xdot", Y[2].min())
