"""The operating group's round two (MODEL.md "The operating group, round two"): Le Duc's
interior ballistics against scipy, the port drive and the loads along the path against
their independent scipy reference (tests/support/port_reference.py), the stuck outcome,
the one fit, and the API's refusals."""
import math

import numpy as np
import pytest
from scipy.integrate import quad

import port_reference as pref
import shoulderfire as sf
from shoulderfire.analyses import mechanism_validation as validation
from shoulderfire.inputs.ammunition import CARTRIDGES, INCH, port_cartridges
from shoulderfire.inputs.gas_port import PORT_NAMES, GasPort
from shoulderfire.inputs.mechanism import GROUP_FIELDS, OUTCOMES, OperatingGroup
from shoulderfire.inputs.path_loads import LOAD_NAMES, PathLoads, ShoulderPad
from shoulderfire.models.interior import bore, bore_area, le_duc

TIGHT = dict(rtol=1e-10, atol=1e-13)


def test_le_duc_fits_its_two_numbers_and_the_barrel_time():
    assert {"5.56x45-M193", "5.56x45-M855", "5.56x45-Wolf-55"} <= set(port_cartridges())
    for c in (CARTRIDGES[n] for n in port_cartridges()):
        a, b, u0 = le_duc(c)
        travel = c.barrel_length - c.case_length
        assert a * travel / (b + travel) == pytest.approx(c.muzzle_velocity, rel=1e-12)
        assert 4 * c.bullet_mass * a ** 2 / (27 * bore_area(c) * b) == pytest.approx(c.peak_pressure, rel=1e-12)
        ra, rb, ru0 = pref.le_duc(c.bullet_mass, bore_area(c), c.muzzle_velocity, travel, c.peak_pressure,
                                  c.bore_time)
        assert (a, b) == pytest.approx((ra, rb), rel=1e-10) and u0 == pytest.approx(ru0, rel=1e-8)
        assert b < travel  # the small root: the peak lies inside the barrel


def test_the_bore_against_quadrature_and_model_md_check_values():
    short = bore(CARTRIDGES["5.56x45-M193"], 11.5 * INCH)
    along = short.along(np.array([1e-4, 0.01, 0.1, short.travel]))
    for u, t, v in zip([1e-4, 0.01, 0.1, short.travel], along["t"], along["v"]):
        want, _ = quad(lambda x: (short.b + x) / (short.a * x), short.u_0, u, epsabs=1e-16, epsrel=1e-13)
        assert t == pytest.approx(want, rel=1e-9)
        assert v == pytest.approx(short.a * u / (short.b + u), rel=1e-14)
    # MODEL.md: a ~ 1143 m/s, b ~ 0.071 m, ~890 m/s at 11.5 in, ports ~200 / ~95 MPa, muzzles ~100 / ~40 MPa.
    assert short.a == pytest.approx(1143, rel=0.01) and short.b == pytest.approx(0.071, rel=0.01)
    assert short.muzzle_velocity == pytest.approx(890, rel=0.01)
    rifle = bore(CARTRIDGES["5.56x45-M193"], 20 * INCH)
    assert rifle.barrel_time == pytest.approx(1.0e-3, rel=1e-9) and rifle.muzzle_velocity == pytest.approx(990)
    ports = rifle.along(np.array([7, 12]) * INCH - CARTRIDGES["5.56x45-M193"].case_length)["p"] / 1e6
    np.testing.assert_allclose(ports, [200, 95], rtol=0.05)
    assert rifle.muzzle_pressure / 1e6 == pytest.approx(40, rel=0.05)
    assert short.muzzle_pressure / 1e6 == pytest.approx(100, rel=0.05)


def _reference(group, rounds, params=None, model="planar"):
    burst = sf.Burst(rounds=rounds, group=group)
    core_params = sf.SpatialParams(**(params or {})) if model == "spatial" else None
    core = sf.simulate(core_params, burst=burst, model=model, **TIGHT)
    port = dict(zip(PORT_NAMES, group.port.row))
    loads = dict(zip(LOAD_NAMES, group.loads.row if group.loads else np.zeros(len(LOAD_NAMES))))
    carrier = {n: getattr(group, n) for n in GROUP_FIELDS}
    ref = pref.solve(params or dict(e=0.0), carrier, port, loads, rounds=rounds, impulse=burst.impulse,
                     duration=burst.duration, max_step=1e-4)
    return core, ref


@pytest.mark.parametrize("model, params", [("planar", None), ("spatial", dict(e=0.04, K3=300.0))])
def test_the_port_drive_with_loads_matches_the_reference(model, params):
    group = OperatingGroup.preset(lower="carbine", upper="11.5-carbine")
    core, ref = _reference(group, 3, params, model)
    assert core.cycle.outcome_names == [ref["outcome"]] == ["complete"]
    np.testing.assert_allclose(core.cycle.shot_times[0], ref["shot_times"], rtol=0, atol=1e-6)
    assert core.theta_end == pytest.approx(ref["y"][1], rel=1e-6)
    assert core.t_reached == pytest.approx(ref["t"], abs=1e-6)
    # The chamber's pressure comes back in Pa, and vents to ~0 by the end.
    assert core.y.shape[0] == (7 if model == "planar" else 9)
    assert core.y[-1].max() > 1e6 and abs(core.y[-1][-1]) < 1e-3 * core.y[-1].max()


@pytest.mark.filterwarnings("ignore::shoulderfire.ParameterWarning")  # a cam far too stiff, on purpose
def test_a_cam_the_spring_cannot_close_sticks_the_carrier():
    # 1 kN of cam lock-up over 8 mm takes more than the returning carrier has, and the
    # spring (~40 N there) cannot beat it: it stops short of battery and stays.
    group = OperatingGroup.preset(lower="carbine", upper="20-rifle").replace(
        loads=PathLoads(F_cam=1000.0, s_u=0.008, F_fr=2.0))
    core, ref = _reference(group, 3)
    assert core.cycle.outcome_names == [ref["outcome"]] == ["stuck"] and "stuck" in OUTCOMES
    assert core.cycle.rounds_fired[0] == 1 == len(ref["shot_times"])
    assert 0 < core.cycle.s_end[0] <= 0.008 and core.cycle.sd_end[0] == 0.0
    assert core.theta_end == pytest.approx(ref["y"][1], rel=1e-6)
    assert core.cycle.s_end[0] == pytest.approx(ref["y"][3], abs=1e-7)


def test_kappa_is_the_one_fit_and_the_prediction_is_reported():
    assert validation.fit_kappa() == pytest.approx(GasPort().kappa, rel=1e-4)
    rows = {r.case: r for r in validation.validation_table()}
    fitted = rows["20-in rifle gas, carbine lower, M193"]
    assert fitted.status.startswith("fitted") and fitted.model_rpm == pytest.approx(771, rel=1e-3)
    short = rows["11.5-in carbine gas, same lower, M193"]
    assert short.model_rpm == pytest.approx(validation.burst_rate(
        OperatingGroup.preset(lower="carbine", upper="11.5-carbine")), rel=1e-12)
    assert short.passes == (abs(short.model_rpm / 1029 - 1) < 0.05)


def test_the_burst_takes_the_uppers_ballistics():
    group = OperatingGroup.preset(lower="carbine", gas="carbine", barrel_length=14.5 * INCH)
    b = sf.Burst(group=group)
    want = bore(CARTRIDGES["5.56x45-M193"], 14.5 * INCH)
    assert b.barrel_time == pytest.approx(want.barrel_time, rel=1e-12)
    assert b.muzzle_velocity == pytest.approx(want.muzzle_velocity, rel=1e-12)
    with pytest.raises(sf.InputError, match="muzzle_velocity"):
        sf.Burst(group=group, muzzle_velocity=915.5)
    with pytest.raises(sf.InputError, match="before the bullet leaves") as err:
        sf.Burst(group=group, duration=0.5e-3)  # a pulse that ends in the bore disagrees with it
    assert err.value.field == "duration"
    longer = b.replace(group=OperatingGroup.preset(lower="carbine", upper="20-rifle"))
    assert longer.muzzle_velocity == pytest.approx(990.0)


@pytest.mark.parametrize("kw, field", [
    (dict(drive="port", J_c=3.0), "J_c"),
    (dict(drive="impulse", port=GasPort()), "port"),
    (dict(mode="fixed", drive="port"), "drive"),
    (dict(drive="piston"), "drive"),
])
def test_bad_drives_are_refused_naming_the_field(kw, field):
    with pytest.raises(sf.InputError) as err:
        OperatingGroup(**kw)
    assert err.value.field == field


@pytest.mark.parametrize("kw, field", [
    (dict(lower="carbin"), "lower"), (dict(upper="12-rifle"), "upper"), (dict(cartridge="5.56x45-M80"), "cartridge"),
    (dict(gas="rifle", barrel_length=11.5 * INCH), "port_distance"),
])
def test_bad_presets_are_refused_naming_the_field(kw, field):
    with pytest.raises(sf.InputError) as err:
        OperatingGroup.preset(**kw)
    assert err.value.field == field


def test_the_rate_falls_with_buffer_mass_and_rises_with_a_suppressor():
    rates = [validation.burst_rate(OperatingGroup.preset(lower="carbine", upper="11.5-carbine", buffer=b))
             for b in ("carbine", "H", "H2", "H3")]
    assert np.all(np.diff(rates) < 0)
    quiet = validation.burst_rate(OperatingGroup.preset(lower="carbine", upper="11.5-carbine", suppressor=True))
    assert quiet > rates[0]
    assert math.isfinite(quiet)


@pytest.mark.parametrize("model, params", [("planar", None), ("spatial", dict(e=0.04, K3=300.0))])
def test_the_bolt_pickup_and_the_one_sided_pad_match_the_reference(model, params):
    base = OperatingGroup.preset(lower="carbine", upper="11.5-carbine")
    group = base.replace(loads=base.loads.replace(m_bolt=0.05), pad=ShoulderPad(K_g=1500.0, C_g=20.0))
    burst = sf.Burst(rounds=3, group=group)
    core_params = sf.SpatialParams(**(params or {})) if model == "spatial" else None
    core = sf.simulate(core_params, burst=burst, model=model, **TIGHT)
    ref = pref.solve(params or dict(e=0.0), {n: getattr(group, n) for n in GROUP_FIELDS},
                     dict(zip(PORT_NAMES, group.port.row)), dict(zip(LOAD_NAMES, group.loads.row)),
                     rounds=3, impulse=burst.impulse, duration=burst.duration, max_step=1e-4,
                     pad=dict(one_sided=True, K_g=1500.0, C_g=20.0))
    assert core.cycle.outcome_names == [ref["outcome"]] == ["complete"]
    np.testing.assert_allclose(core.cycle.shot_times[0], ref["shot_times"], rtol=0, atol=1e-6)
    assert core.theta_end == pytest.approx(ref["y"][1], rel=1e-6)
    # Both change the burst: against the same group without them.
    plain = sf.simulate(core_params, burst=sf.Burst(rounds=3, group=base), model=model, **TIGHT)
    assert abs(plain.cycle.shot_times[0][-1] - core.cycle.shot_times[0][-1]) > 1e-4


def test_the_pickup_keeps_the_momentum_along_the_bore():
    """M_A x_dot - m s_dot (m the mass moving with the carrier) across the pick-up at s_u:
    the carrier's s_dot falls by m_bolt / m_c and x_dot barely moves."""
    base = OperatingGroup.preset(lower="carbine", upper="20-rifle")
    group = base.replace(loads=base.loads.replace(m_bolt=0.05))
    s_u, m_c, m_bolt = group.loads.s_u, group.m_c, 0.05
    burst = sf.Burst(rounds=1, group=group)
    coarse = sf.simulate(burst=burst, t_eval=np.linspace(0, 0.01, 2001))
    k = int(np.argmax(coarse.y[4] >= s_u))
    t_eval = np.linspace(coarse.t[k - 1], coarse.t[k], 4001)
    fine = sf.simulate(burst=burst, t_eval=t_eval)
    xd, sd = fine.y[2], fine.y[5]
    # The first sample past the pick-up: where s_dot drops (by s alone, a sample a root's
    # tolerance past the event can still read s a hair below s_u).
    j = int(np.argmin(np.diff(sd))) + 1
    assert fine.y[4][j - 1] < s_u + 1e-8 and fine.y[4][j] == pytest.approx(s_u, abs=1e-8)
    ma = sf.Params().MA
    before, after = ma * xd[j - 1] - (m_c - m_bolt) * sd[j - 1], ma * xd[j] - m_c * sd[j]
    assert sd[j] == pytest.approx((m_c - m_bolt) / m_c * sd[j - 1], rel=2e-3)
    assert after == pytest.approx(before, abs=2e-3 * abs(before))


def test_round_two_fields_vary_per_row_like_single_solves():
    """A batch varying the barrel, the inflow constant, a load and the grip: each row is the
    single solve of its own group (its upper's barrel time and muzzle velocity included)."""
    group = OperatingGroup.preset(lower="carbine", gas="carbine", barrel_length=0.292).replace(pad=ShoulderPad())
    values = {"barrel_length": np.array([10.3, 14.5, 20.0]) * INCH, "kappa": np.array([4.5e-4, 4.9e-4, 5.3e-4]),
              "F_fr": np.array([2.0, 5.0, 8.0]), "K_g": np.array([0.0, 500.0, 1500.0])}
    burst = sf.Burst(rounds=4, group=group)
    batch = sf.simulate_batch({"K1": np.full(3, 2000.0)}, burst, burst_values=values)
    for i in range(3):
        one = group.with_values(**{k: float(v[i]) for k, v in values.items()})
        res = sf.simulate(burst=sf.Burst(rounds=4, group=one))
        assert batch.cycle.shot_times[i] == pytest.approx(res.cycle.shot_times[0], abs=1e-12)
        assert res.burst.muzzle_velocity == pytest.approx(bore(CARTRIDGES["5.56x45-M193"],
                                                               values["barrel_length"][i]).muzzle_velocity)


def test_a_round_two_field_the_group_lacks_is_refused():
    plain = OperatingGroup()
    with pytest.raises(sf.InputError, match="port drive") as err:
        plain.with_values(kappa=5e-4)
    assert err.value.field == "kappa"
    with pytest.raises(sf.InputError, match="pad"):
        plain.with_values(K_g=100.0)
    with pytest.raises(sf.InputError, match="port drive"):
        sf.simulate_batch({"K1": np.full(2, 2000.0)}, sf.Burst(group=plain), burst_values={"kappa": [4e-4, 5e-4]})
    assert plain.with_values(F_fr=3.0).loads.F_fr == 3.0  # loads act with either drive


@pytest.mark.filterwarnings("ignore::shoulderfire.ParameterWarning")
def test_energy_is_conserved_with_a_one_sided_pad_and_a_grip():
    """No gas on the weapon, no dampers, no friction, the carrier's drive too weak to reach the
    buffer, and the shoulder a pad that cannot pull beside an elastic grip: after the drive
    ends the total energy (the pad's spring counted only while it presses) is constant until
    the return, across the pad's losses and regains of contact."""
    import carrier_reference as cref

    params = sf.Params(C1=0.0, C2=0.0)
    group = OperatingGroup(c_f=0.0, J_c=0.9, pad=ShoulderPad(K_g=800.0, C_g=0.0))
    res = sf.simulate(params, sf.Burst(rounds=2, impulse=0.0, group=group), t_eval=np.linspace(0, 0.1, 2001),
                      **TIGHT)
    assert res.cycle.outcome_names == ["short-stroke"]
    rp = cref.parameters({**{f: getattr(params, f) for f in sf.Params.FIELDS}, "e": 0.0},
                         {n: getattr(group, n) for n in GROUP_FIELDS})
    s, x = res.y[4], res.y[0]
    moving = (res.t > group.t_port + group.d_c + 1e-4) & (s > 1e-6)
    assert moving.sum() > 100 and (x[moving] > params.X0).any() and (x[moving] < params.X0).any()
    free = np.where(x > params.X0, 0.5 * params.K1 * (x - params.X0) ** 2, 0.0)  # the pad does not pull
    grip = 0.5 * 800.0 * (x - params.X0) ** 2
    energies = [cref.energy(rp, np.array([y[0], y[1], 0.0, y[4], y[2], y[3], 0.0, y[5]])) - f + g
                for y, f, g in zip(res.y.T[moving], free[moving], grip[moving])]
    assert np.ptp(energies) < 1e-8 * max(1.0, abs(np.mean(energies)))


def test_a_sealed_chamber_is_taken_and_its_pressure_only_grows_before_the_vent():
    """tau_leak = inf seals the chamber (the core's domain says so; the Python upper too)."""
    sealed = OperatingGroup.preset(lower="carbine", upper="20-rifle")
    sealed = sealed.replace(port=sealed.port.replace(tau_leak=math.inf))
    res = sf.simulate(burst=sf.Burst(rounds=3, group=sealed), t_eval=np.linspace(0, 2e-3, 401))
    assert res.success and res.cycle.rounds_fired[0] == 3
    p_k, s = res.y[-1], res.y[4]
    before = s < sealed.port.s_vent  # in battery and unvented: inflow only, no leak
    locked = before & (s == 0.0)
    assert np.all(np.diff(p_k[locked]) >= 0) and p_k[locked].max() > 0


def test_the_benches_rate_matched_impulse_fires_at_the_port_drives_rate():
    # The engine bench, profile_cycle and benches/port_drive_cost.py price the port drive
    # against the impulse that fires the same gun at the same rate (examples/common/rows.rs,
    # J_C_AT_PORT_RATE): it must, or the two bursts solve different lengths of time.
    import dataclasses
    import pathlib
    import re

    rows = (pathlib.Path(__file__).resolve().parents[2] / "examples" / "common" / "rows.rs").read_text()
    j_c = float(re.search(r"pub const J_C_AT_PORT_RATE: f64 = ([\d.]+);", rows).group(1))
    port = sf.OperatingGroup.preset(lower="carbine")
    impulse = dataclasses.replace(port, drive="impulse", port=None, J_c=j_c)
    rate = [sf.simulate(burst=sf.Burst(rounds=10, group=g)).cycle.cyclic_rate[0] for g in (port, impulse)]
    assert port.drive == "port" and rate[0] == pytest.approx(771.0, abs=1.0)
    # 0.01 N s moves the rate by ~6 rpm here: the constant is the grid's nearest.
    assert abs(rate[1] - rate[0]) < 3.0
