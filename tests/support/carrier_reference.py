"""The operating group (MODEL.md "The operating group") derived with sympy from its
energies and integrated with scipy's solve_ivp and its event location: shares no code
with the Rust core (which writes the carrier as a point-mass correction to each model),
so agreement between the two is evidence, not tautology.

The derivation is the spatial model's with the carrier: q = (x, theta, psi, s), the rest of
the weapon M_A - m_c at p(x, delta) with I_A, the carrier m_c at p(x - s, delta). With e = 0
psi stays at psi0 and (x, theta, s) are the planar model's with the carrier."""
from __future__ import annotations

import functools
import math

import numpy as np
import sympy as sp
from scipy.integrate import solve_ivp

from reference_model import pulse_pieces
from spatial_reference import full_params

CARRIER = dict(m_c=0.47, k_s=400.0, s_pre=0.10, c_f=3.0, s_max=0.085, s_feed=0.072, k_b=2e6, c_b=900.0,
               J_c=2.6, t_port=0.8e-3, d_c=2e-3, t_lock=8e-3)
NAMES = ("MA", "MB", "IA", "IB", "K1", "K2", "C1", "C2", "L0", "delta0", "X0", "delta", "delta_p", "theta0",
         "g", "e", "IT", "K3", "C3", "psi0", "Px", "Ptheta", "Lm", "m_c", "k_s", "s_pre", "c_f")


@functools.lru_cache(maxsize=None)
def derivation():
    """(M, f, P, forces, qs, qds) with M(q) q_ddot = f of q = (x, theta, psi, s) under the
    axial gas force F, a device's normal forces Fv and Fh at the muzzle, the carrier drive
    Fc and the buffer force Fb (the last two on s only)."""
    t = sp.Symbol("t")
    P = {n: sp.Symbol(n, real=True) for n in NAMES}
    F, Fv, Fh, Fc, Fb = sp.symbols("F Fv Fh Fc Fb", real=True)
    x, th, ps, s = (sp.Function(n)(t) for n in ("x", "theta", "psi", "s"))
    q = [x, th, ps, s]
    qd = [sp.diff(c, t) for c in q]
    rz = sp.Matrix([[sp.cos(ps), -sp.sin(ps), 0], [sp.sin(ps), sp.cos(ps), 0], [0, 0, 1]])
    ry = sp.Matrix([[sp.cos(th), 0, -sp.sin(th)], [0, 1, 0], [sp.sin(th), 0, sp.cos(th)]])

    def point(u, v):
        return rz * sp.Matrix([u * sp.cos(th) - v * sp.sin(th), -P["e"], u * sp.sin(th) + v * sp.cos(th)])

    pa, pc, pb = point(x, P["delta"]), point(x - s, P["delta"]), point(P["L0"], P["delta0"])
    va, vc, vb = pa.diff(t), pc.diff(t), pb.diff(t)
    T = ((P["MA"] - P["m_c"]) * va.dot(va) + P["m_c"] * vc.dot(vc) + P["MB"] * vb.dot(vb)
         + (P["IA"] + P["IB"]) * (qd[1] ** 2 + qd[2] ** 2 * sp.cos(th) ** 2) + P["IT"] * qd[2] ** 2) / 2
    V = (P["K2"] * (th - P["theta0"]) ** 2 / 2 + P["K1"] * (x - P["X0"]) ** 2 / 2
         + P["K3"] * (ps - P["psi0"]) ** 2 / 2 + P["k_s"] * (s + P["s_pre"]) ** 2 / 2
         + P["g"] * (P["MB"] * pb[2] + (P["MA"] - P["m_c"]) * pa[2] + P["m_c"] * pc[2])
         - P["Px"] * x - P["Ptheta"] * th)
    R = (P["C1"] * qd[0] ** 2 + P["C2"] * qd[1] ** 2 + P["C3"] * qd[2] ** 2 + P["c_f"] * qd[3] ** 2) / 2
    n_v, n_h = rz * ry * sp.Matrix([0, 0, 1]), rz * sp.Matrix([0, 1, 0])
    pm = point(x + P["Lm"], P["delta_p"])
    G = -Fv * n_v + Fh * n_h
    Q = [-F, F * P["delta_p"], -F * P["e"] * sp.cos(th), Fc - Fb]
    Q = [Q[i] + G.dot(pm.diff(q[i])) for i in range(4)]
    qs = sp.symbols("x_ theta_ psi_ s_", real=True)
    qds = sp.symbols("xd_ thetad_ psid_ sd_", real=True)
    qdds = sp.symbols("xdd_ thetadd_ psidd_ sdd_", real=True)
    subs = {**{sp.diff(c, t, 2): v for c, v in zip(q, qdds)}, **{a: b for a, b in zip(qd, qds)},
            **{a: b for a, b in zip(q, qs)}}
    eqs = []
    for i in range(4):
        lhs = sp.diff(sp.diff(T, qd[i]), t) - sp.diff(T, q[i]) + sp.diff(V, q[i]) + sp.diff(R, qd[i]) - Q[i]
        eqs.append(sp.expand(lhs.subs(subs)))
    M = sp.Matrix(4, 4, lambda i, j: sp.diff(eqs[i], qdds[j]))
    f = sp.Matrix([-(eqs[i].subs({a: 0 for a in qdds})) for i in range(4)])
    energy = (T.subs(subs) + V.subs(subs))
    return M, f, P, (F, Fv, Fh, Fc, Fb), qs, qds, energy


@functools.lru_cache(maxsize=None)
def _compiled():
    M, f, P, forces, qs, qds, energy = derivation()
    args = [*qs, *qds, *forces, *(P[n] for n in NAMES)]
    return (sp.lambdify(args, M, "numpy", cse=True), sp.lambdify(args, f, "numpy", cse=True),
            sp.lambdify([*qs, *qds, *(P[n] for n in NAMES)], energy, "numpy"))


def parameters(params=None, carrier=None, gravity="compensated"):
    """MODEL.md's parameters with the gravity mode applied, and the carrier's."""
    return {**full_params(params, gravity), **CARRIER, **(carrier or {})}


def system(p, y, forces):
    """(M, f) at the full state y = (x, theta, psi, s, rates) under forces (F, Fv, Fh, Fc, Fb)."""
    m_fn, f_fn, _ = _compiled()
    args = [*y, *forces, *(p[n] for n in NAMES)]
    return np.array(m_fn(*args), dtype=float), np.array(f_fn(*args), dtype=float).ravel()


def energy(p, y):
    """T + V (J) of the full state y (8,), springs, weight and preload included."""
    return float(_compiled()[2](*y, *(p[n] for n in NAMES)))


def free_rhs(p, y, forces):
    """dy/dt with the carrier free."""
    M, f = system(p, y, forces)
    return np.concatenate([y[4:], np.linalg.solve(M, f)])


def locked_rhs(p, y, forces):
    """dy/dt in battery (s = s_dot = 0), and the bolt face's reaction N."""
    M, f = system(p, y, forces)
    a = np.linalg.solve(M[:3, :3], f[:3])
    reaction = float(M[3, :3] @ a - f[3])
    return np.concatenate([y[4:7], [0.0], a, [0.0]]), reaction


def solve(params=None, carrier=None, *, rounds=5, mode="automatic", pulls=None, t_end=1.0, shape="half-sine",
          impulse=6.0, duration=3e-3, barrel_time=1e-3, rate_rpm=600.0, eta=0.0, kappa_v=0.0, kappa_h=0.0,
          gravity="compensated", rtol=1e-11, atol=1e-13, max_step=2e-5):
    """The cycling burst by MODEL.md's rules: returns dict(shot_times, y (8,) at the end,
    t_end reached, rounds_fired, travel, outcome, and the largest s_dot and buffer force over
    its steps, peak_sd and peak_fb). The solve ends past the last shot's
    pulse plus one nominal period 60 / rate_rpm, or at t_end."""
    p = parameters(params, carrier, gravity)
    edges, force = pulse_pieces(shape, impulse, duration, barrel_time)
    tb = barrel_time
    tail = 60.0 / rate_rpm
    extent = max(duration, tb, p["t_port"] + p["d_c"])
    shots, travel = [0.0], []
    t_stop = min(t_end, extent + tail) if rounds == 1 else t_end
    y = np.array([p["X0"], p["theta0"], p["psi0"], 0.0, 0, 0, 0, 0], dtype=float)
    phase, t, cycle_max, short = "locked", 0.0, 0.0, False
    peak_sd = peak_fb = 0.0

    def forces(tt, yy, ph, ref=None):
        # Which pieces act is decided at `ref` (inside the segment), their values at tt.
        r = tt if ref is None else ref
        k = max(i for i, ts in enumerate(shots) if ts <= r)
        u, ur = tt - shots[k], r - shots[k]
        nxt = shots[k + 1] if k + 1 < len(shots) else math.inf
        F = force(min(max(u, 0.0), edges[-1])) if 0 <= ur < edges[-1] and r < nxt else 0.0
        jet = ur >= tb
        axial = (1 - eta) * F if jet else F
        fv, fh = (kappa_v * F, kappa_h * F) if jet else (0.0, 0.0)
        fc = 0.0
        for ts in shots:
            w, wr = tt - ts - p["t_port"], r - ts - p["t_port"]
            if 0 <= wr < p["d_c"]:
                fc += math.pi * p["J_c"] / (2 * p["d_c"]) * math.sin(math.pi * w / p["d_c"])
        fb = p["k_b"] * (yy[3] - p["s_max"]) + p["c_b"] * yy[7] if ph == "contact" else 0.0
        return axial, fv, fh, fc, fb

    def cuts():
        out = set()
        for ts in shots:
            out.update(ts + e for e in edges)
            out.update([ts + tb, ts + p["t_port"], ts + p["t_port"] + p["d_c"]])
        return sorted(c for c in out if c > t + 1e-15)

    while t < t_stop:
        if phase == "locked":
            _, n0 = locked_rhs(p, y, forces(t, y, phase))
            if n0 < 0:
                phase = "free"
        nxt = min([c for c in cuts()] + [t_stop])
        tm = 0.5 * (t + nxt)

        def f(tt, yy, ph=phase, tm=tm):
            fr = forces(tt, yy, ph, tm)
            return locked_rhs(p, yy, fr)[0] if ph == "locked" else free_rhs(p, yy, fr)

        events = []
        if phase == "locked":
            def unlock(tt, yy, tm=tm):
                return locked_rhs(p, yy, forces(tt, yy, "locked", tm))[1]
            unlock.terminal, unlock.direction = True, -1
            events = [unlock]
        elif phase == "free":
            def contact(tt, yy):
                return yy[3] - p["s_max"]
            contact.terminal, contact.direction = True, 1

            def home(tt, yy):
                return yy[3]
            home.terminal, home.direction = True, -1
            events = [contact, home]
        else:
            def separate(tt, yy):
                return p["k_b"] * (yy[3] - p["s_max"]) + p["c_b"] * yy[7]
            separate.terminal, separate.direction = True, -1
            events = [separate]
        sol = solve_ivp(f, (t, nxt), y, method="DOP853", rtol=rtol, atol=atol, events=events, max_step=max_step)
        if not sol.success:
            raise RuntimeError(sol.message)
        if phase != "locked":
            cycle_max = max(cycle_max, float(sol.y[3].max()))
            peak_sd = max(peak_sd, float(sol.y[7].max()))
        if phase == "contact":
            peak_fb = max(peak_fb, float((p["k_b"] * (sol.y[3] - p["s_max"]) + p["c_b"] * sol.y[7]).max()))
        hit = [(float(te[0]), i) for i, te in enumerate(sol.t_events) if len(te)]
        if not hit:
            t, y = nxt, sol.y[:, -1]
            continue
        te, i = min(hit)
        y = sol.y_events[i][0].copy()
        if phase != "locked":
            cycle_max = max(cycle_max, float(y[3]))
        t = te
        if phase == "locked":
            phase = "free"
        elif phase == "free" and i == 0:
            phase = "contact"
        elif phase == "contact":
            phase = "free"
        else:  # the return: plastic, the other coordinates' momenta kept
            M, _ = system(p, y, (0, 0, 0, 0, 0))
            y[4:7] += np.linalg.solve(M[:3, :3], M[:3, 3] * y[7])
            y[3] = y[7] = 0.0
            phase = "locked"
            travel.append(cycle_max)
            if cycle_max < p["s_feed"]:
                short = True
                t_stop = min(t_end, max(te, shots[-1] + extent) + tail)
            elif len(shots) < rounds:
                nxt_shot = te + p["t_lock"]
                if mode == "semi":
                    nxt_shot = max(pulls[len(shots)], nxt_shot)
                shots.append(nxt_shot)
                cycle_max = 0.0
                if len(shots) == rounds:
                    t_stop = min(t_end, nxt_shot + extent + tail)
    outcome = "short-stroke" if short else "complete" if len(shots) == rounds else "cut by t_end"
    return dict(shot_times=np.array(shots), y=y, t=t, rounds_fired=len(shots), travel=np.array(travel),
                outcome=outcome, params=p, peak_sd=peak_sd, peak_fb=peak_fb)
