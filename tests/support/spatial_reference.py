"""The spatial model derived from MODEL.md's kinematics with sympy (Lagrange's
equations of the second kind), integrated with scipy: shares no code with the Rust
core, so agreement between the two is evidence, not tautology."""
from __future__ import annotations

import functools
import math

import numpy as np
import sympy as sp
from scipy.integrate import solve_ivp

from reference_model import PAPER, pulse_pieces

YAW_DEFAULTS = dict(e=0.05, IT=1.0, K3=80.0, C3=95.0, psi0=0.0)
#: The muzzle (MODEL.md "The muzzle point") and a bare device.
DEVICE_DEFAULTS = dict(Lm=0.5, eta=0.0, kappa_v=0.0, kappa_h=0.0, v0=915.0)
NAMES = ("MA", "MB", "IA", "IB", "K1", "K2", "C1", "C2", "L0", "delta0", "X0", "delta", "delta_p", "theta0",
         "g", "e", "IT", "K3", "C3", "psi0", "Px", "Ptheta", "Lm")


@functools.lru_cache(maxsize=None)
def derivation():
    """(M, f, symbols) with M(q) q_ddot = f(t, q, q_dot), derived symbolically, under the
    axial gas force F and a device's normal forces Fv (its up ports' reaction, along -n_v)
    and Fh (its right ports' reaction, along +n_h) applied at the muzzle p_M."""
    t = sp.Symbol("t")
    P = {n: sp.Symbol(n, real=True) for n in NAMES}
    F, Fv, Fh = sp.symbols("F Fv Fh", real=True)
    x, th, ps = (sp.Function(n)(t) for n in ("x", "theta", "psi"))
    q = [x, th, ps]
    qd = [sp.diff(c, t) for c in q]

    def point(u, v):  # MODEL.md: p(u, v) = Rz(psi) [(0, -e, 0) + (u cos th - v sin th, 0, u sin th + v cos th)]
        rz = sp.Matrix([[sp.cos(ps), -sp.sin(ps), 0], [sp.sin(ps), sp.cos(ps), 0], [0, 0, 1]])
        return rz * sp.Matrix([u * sp.cos(th) - v * sp.sin(th), -P["e"], u * sp.sin(th) + v * sp.cos(th)])

    pa, pb = point(x, P["delta"]), point(P["L0"], P["delta0"])
    va, vb = pa.diff(t), pb.diff(t)
    T = (P["MA"] * va.dot(va) + P["MB"] * vb.dot(vb)
         + (P["IA"] + P["IB"]) * (qd[1] ** 2 + qd[2] ** 2 * sp.cos(th) ** 2) + P["IT"] * qd[2] ** 2) / 2
    V = (P["K2"] * (th - P["theta0"]) ** 2 / 2 + P["K1"] * (x - P["X0"]) ** 2 / 2
         + P["MB"] * P["g"] * pb[2] + P["MA"] * P["g"] * pa[2] - P["Px"] * x - P["Ptheta"] * th
         + P["K3"] * (ps - P["psi0"]) ** 2 / 2)
    R = (P["C1"] * qd[0] ** 2 + P["C2"] * qd[1] ** 2 + P["C3"] * qd[2] ** 2) / 2
    Q = [-F, F * P["delta_p"], -F * P["e"] * sp.cos(th)]
    # The device's forces at the muzzle, Q_q = G . dp_M/dq, with n_v = Rz Ry e_Z and n_h = Rz e_Y.
    rz = sp.Matrix([[sp.cos(ps), -sp.sin(ps), 0], [sp.sin(ps), sp.cos(ps), 0], [0, 0, 1]])
    ry = sp.Matrix([[sp.cos(th), 0, -sp.sin(th)], [0, 1, 0], [sp.sin(th), 0, sp.cos(th)]])
    n_v, n_h = rz * ry * sp.Matrix([0, 0, 1]), rz * sp.Matrix([0, 1, 0])
    pm = point(x + P["Lm"], P["delta_p"])
    G = -Fv * n_v + Fh * n_h
    Q = [Q[i] + G.dot(pm.diff(q[i])) for i in range(3)]
    # Plain symbols for the coordinates and rates.
    qs = sp.symbols("x_ theta_ psi_", real=True)
    qds = sp.symbols("xd_ thetad_ psid_", real=True)
    qdds = sp.symbols("xdd_ thetadd_ psidd_", real=True)
    subs = {**{sp.diff(c, t, 2): s for c, s in zip(q, qdds)}, **{a: b for a, b in zip(qd, qds)},
            **{a: b for a, b in zip(q, qs)}}
    eqs = []
    for i in range(3):
        lhs = sp.diff(sp.diff(T, qd[i]), t) - sp.diff(T, q[i]) + sp.diff(V, q[i]) + sp.diff(R, qd[i]) - Q[i]
        eqs.append(sp.expand(lhs.subs(subs)))
    M = sp.Matrix(3, 3, lambda i, j: sp.diff(eqs[i], qdds[j]))
    f = sp.Matrix([-(eqs[i].subs({a: 0 for a in qdds})) for i in range(3)])
    # The muzzle point's velocity, for the launch (MODEL.md "Launch").
    vm = pm.diff(t).subs(subs)
    d = (rz * ry * sp.Matrix([1, 0, 0])).subs(subs)
    return M, f, P, (F, Fv, Fh), qs, qds, vm, d


@functools.lru_cache(maxsize=None)
def _compiled():
    M, f, P, forces, qs, qds, vm, d = derivation()
    args = [*qs, *qds, *forces, *(P[n] for n in NAMES)]
    return (sp.lambdify(args, M, "numpy"), sp.lambdify(args, f, "numpy"), sp.lambdify(args, vm, "numpy"),
            sp.lambdify(args, d, "numpy"))


def energy_function(p, gravity="compensated"):
    """T + V (J) of state y (6,) for parameters ``p`` (a mapping): the derived mass matrix's
    kinetic energy and MODEL.md's potential (springs, gravity and its preload)."""
    M, _, P, _, qs, _, _, _ = derivation()
    full = full_params(p, gravity)
    subs = {P[n]: full[n] for n in NAMES}
    x, th, ps = qs
    V = (P["K2"] * (th - P["theta0"]) ** 2 / 2 + P["K1"] * (x - P["X0"]) ** 2 / 2 + P["K3"] * (ps - P["psi0"]) ** 2 / 2
         + P["g"] * (P["MB"] * (P["L0"] * sp.sin(th) + P["delta0"] * sp.cos(th))
                     + P["MA"] * (x * sp.sin(th) + P["delta"] * sp.cos(th))) - P["Px"] * x - P["Ptheta"] * th)
    m_fn = sp.lambdify(qs, M.subs(subs), "numpy")
    v_fn = sp.lambdify(qs, V.subs(subs), "numpy")

    def energy(y):
        qd = np.asarray(y[3:], dtype=float)
        return 0.5 * qd @ np.array(m_fn(*y[:3]), dtype=float) @ qd + float(v_fn(*y[:3]))
    return energy


def full_params(p, gravity="compensated"):
    """MODEL.md's parameters with the gravity mode applied (g and the preload)."""
    p = {**PAPER, **YAW_DEFAULTS, **DEVICE_DEFAULTS, **(p or {})}
    g = 0.0 if gravity == "off" else p["g"]
    th0 = p["theta0"]
    if gravity == "compensated":
        px = p["MA"] * g * math.sin(th0)
        pt = g * (p["MB"] * (p["L0"] * math.cos(th0) - p["delta0"] * math.sin(th0))
                  + p["MA"] * (p["X0"] * math.cos(th0) - p["delta"] * math.sin(th0)))
    else:
        px = pt = 0.0
    return {**p, "g": g, "Px": px, "Ptheta": pt}


def accel(p, y, force, fv=0.0, fh=0.0):
    """q_ddot (3,) of the sympy-derived equations at state y (6,) under the axial force
    ``force`` and the device's normal forces ``fv``, ``fh`` (N)."""
    m_fn, f_fn = _compiled()[:2]
    args = [*y, force, fv, fh, *(p[n] for n in NAMES)]
    return np.linalg.solve(np.array(m_fn(*args), dtype=float), np.array(f_fn(*args), dtype=float).ravel())


def launch_direction(p, y):
    """(horizontal, vertical) angle of the bullet's launch v0 d + dp_M/dt at state y."""
    _, _, vm_fn, d_fn = _compiled()
    args = [*y, 0.0, 0.0, 0.0, *(p[n] for n in NAMES)]
    v = p["v0"] * np.array(d_fn(*args), dtype=float).ravel() + np.array(vm_fn(*args), dtype=float).ravel()
    return _aim_angles(p, v)


def _aim_angles(p, d):
    def rz(a):
        return np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])

    def ry(a):  # turns e_X up toward e_Z
        return np.array([[math.cos(a), 0, -math.sin(a)], [0, 1, 0], [math.sin(a), 0, math.cos(a)]])

    a = np.linalg.inv(ry(p["theta0"])) @ np.linalg.inv(rz(p["psi0"])) @ d
    return math.atan(-a[1] / a[0]), math.atan(a[2] / a[0])


def shot_direction(p, y):
    """(horizontal, vertical) angle of the bore at state y in the aim frame (MODEL.md)."""
    def rz(a):
        return np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])

    def ry(a):  # turns e_X up toward e_Z
        return np.array([[math.cos(a), 0, -math.sin(a)], [0, 1, 0], [math.sin(a), 0, math.cos(a)]])

    d = rz(y[2]) @ ry(y[1]) @ np.array([1.0, 0, 0])
    a = np.linalg.inv(ry(p["theta0"])) @ np.linalg.inv(rz(p["psi0"])) @ d
    return math.atan(-a[1] / a[0]), math.atan(a[2] / a[0])


def solve_spatial_reference(p=None, gravity="compensated", shape="half-sine", rounds=3, rate_rpm=600.0,
                            impulse=6.0, duration=3e-3, barrel_time=1e-3, t_end=0.3, rtol=1e-11, atol=1e-13,
                            launches=None):
    """Integrate piece by piece between pulse edges and muzzle exits; returns (y(t_end),
    [(h, v) of the bore per shot]); with a list ``launches``, each shot's launch (h, v) is
    appended to it. A device (``eta``, ``kappa_v``, ``kappa_h`` in ``p``) acts on the jet,
    the part of each pulse after its muzzle exit."""
    p = full_params(p, gravity)
    edges, force = pulse_pieces(shape, impulse, duration, barrel_time)
    period = 60.0 / rate_rpm
    exits = [k * period + barrel_time for k in range(rounds)]
    cuts = sorted({0.0, t_end, *exits, *(k * period + e for k in range(rounds) for e in edges
                                         if k * period + e < t_end)})
    y = np.array([p["X0"], p["theta0"], p["psi0"], 0.0, 0.0, 0.0])
    shots = []
    for a, b in zip(cuts[:-1], cuts[1:]):
        k = int((0.5 * (a + b)) // period)
        on = k < rounds and 0.5 * (a + b) - k * period < edges[-1]
        jet = on and 0.5 * (a + b) - k * period > barrel_time
        axial, kv, kh = (1.0 - p["eta"], p["kappa_v"], p["kappa_h"]) if jet else (1.0, 0.0, 0.0)

        def rhs(t, yy, k=k, on=on, axial=axial, kv=kv, kh=kh):
            f = force(t - k * period) if on else 0.0
            return np.concatenate([yy[3:], accel(p, yy, axial * f, kv * f, kh * f)])

        sol = solve_ivp(rhs, (a, b), y, method="DOP853", rtol=rtol, atol=atol)
        assert sol.success, sol.message
        y = sol.y[:, -1]
        if any(abs(b - e) < 1e-15 for e in exits):
            shots.append(shot_direction(p, y))
            if launches is not None:
                launches.append(launch_direction(p, y))
    return y, shots
