"""Shots from ammunition: cartridges by the momentum rule, pressure curves, the CLI."""
import math

import numpy as np
import pytest

import shoulderfire as sf
from shoulderfire.command.cli import main
from shoulderfire.inputs.ammunition import CARTRIDGES, Cartridge

GRAIN = 0.06479891e-3  # kg


def test_two_cartridges_by_hand():
    # 5.56 mm: 62 gr bullet at 3,000 ft/s, 26 gr charge; 7.62 mm: 9.53 g at 838 m/s, 2.98 g.
    b = sf.Burst.from_cartridge(bullet_mass_gr=62, muzzle_velocity_fps=3000, charge_mass_gr=26, barrel_length_in=20)
    v = 3000 * 0.3048
    assert b.impulse == pytest.approx(62 * GRAIN * v + 26 * GRAIN * 1.75 * v, rel=1e-12)  # 6.3696 N s
    assert b.impulse == pytest.approx(6.3696, abs=1e-4)
    assert b.barrel_time == pytest.approx(2 * 20 * 0.0254 / v, rel=1e-12) and b.shape == "bore-exp"
    assert b.duration == pytest.approx(3 * b.barrel_time)
    c = Cartridge.of(bullet_mass_g=9.53, muzzle_velocity=838.0, charge_mass_g=2.98, barrel_length=0.559,
                     gas_velocity_factor=1.5)
    assert c.impulse == pytest.approx(9.53e-3 * 838 + 2.98e-3 * 1.5 * 838, rel=1e-12)  # 11.72 N s
    v_free, e_free = c.free_recoil(4.1)
    assert v_free == pytest.approx(c.impulse / 4.1) and e_free == pytest.approx(c.impulse ** 2 / 8.2)
    # The simulation's free recoil is the same closed form.
    res = sf.simulate(sf.Params(MA=4.1), sf.Burst.from_cartridge(9.53, 838.0, 2.98, 0.559, 1.5, rate_rpm=550))
    assert res.free_recoil_energy == pytest.approx(e_free, rel=1e-12)
    assert CARTRIDGES["5.56x45-M855"].impulse == pytest.approx(b.impulse, rel=1e-12)
    assert "source" in CARTRIDGES["5.56x45-M855"].describe()


def test_units_are_never_guessed():
    with pytest.raises(sf.InputError, match="exactly one of `bullet_mass_g` or `bullet_mass_gr`"):
        sf.Burst.from_cartridge(muzzle_velocity=900, charge_mass_g=1.7, barrel_length=0.5)
    with pytest.raises(sf.InputError, match="not \\['bullet_mass_g', 'bullet_mass_gr'\\]"):
        sf.Burst.from_cartridge(4.0, 900, 1.7, 0.5, bullet_mass_gr=62)
    with pytest.raises(sf.InputError, match="not both"):
        sf.Burst.from_cartridge(4.0, cartridge="5.56x45-M855")
    with pytest.raises(sf.InputError, match="cartridge"):
        sf.Burst.from_cartridge(cartridge="9mm-unknown")
    with pytest.raises(sf.InputError, match="bullet_mass"):
        sf.Burst.from_cartridge(-4.0, 900, 1.7, 0.5)
    a = sf.Burst.from_cartridge(4.0176, 914.4, 1.6848, 0.508)
    b = sf.Burst.from_cartridge(bullet_mass_gr=4.0176e-3 / GRAIN, muzzle_velocity_fps=3000,
                                charge_mass_gr=1.6848e-3 / GRAIN, barrel_length_in=20)
    assert a.impulse == pytest.approx(b.impulse, rel=1e-12) and a.barrel_time == pytest.approx(b.barrel_time)


def test_pressure_curve_with_a_closed_form_integral(tmp_path):
    # A triangle from 0 to 400 MPa at 0.4 ms and back to 0 at 2 ms on a 5.7 mm bore:
    # the force integral is 1/2 x 2 ms x 400 MPa x pi d^2 / 4.
    area = math.pi * 5.7e-3 ** 2 / 4
    b = sf.Burst.from_pressure([0.0, 0.4, 2.0], [0.0, 400.0, 0.0], 5.7)
    assert b.impulse == pytest.approx(0.5 * 2e-3 * 400e6 * area, rel=1e-12)
    assert b.shape == "tabulated" and b.duration == pytest.approx(2e-3)
    assert b.force(0.4e-3) == pytest.approx(400e6 * area, rel=1e-12)
    scaled = sf.Burst.from_pressure([0.0, 0.4, 2.0], [0.0, 400.0, 0.0], 5.7, impulse=5.0)
    t = np.linspace(0, 2e-3, 20001)
    assert np.trapezoid(scaled.force(t, 0.3), t) == pytest.approx(5.0, rel=1e-6)
    csv = tmp_path / "p.csv"
    csv.write_text("t (s),pressure (kPa)\n0,0\n0.0004,400000\n0.002,0\n")
    assert sf.Burst.from_pressure_csv(str(csv), 5.7).impulse == pytest.approx(b.impulse, rel=1e-12)
    bad = tmp_path / "bad.csv"
    bad.write_text("t,pressure\n0,0\n1,2\n")
    with pytest.raises(sf.InputError, match="need their unit"):
        sf.Burst.from_pressure_csv(str(bad), 5.7)
    with pytest.raises(sf.InputError, match="pressure"):
        sf.Burst.from_pressure([0.0, 1.0], [0.0, -1.0], 5.7)


def test_cli_and_scenario_file_take_ammunition(tmp_path, capsys):
    import json

    assert main(["simulate", "--cartridge", "5.56x45-M855", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    res = sf.simulate(burst=sf.Burst.from_cartridge(cartridge="5.56x45-M855"))
    assert d["theta_end_mrad"] == pytest.approx(1e3 * res.theta_end, rel=1e-12)
    assert main(["simulate", "--bullet-mass-g", "9.53", "--muzzle-velocity", "838", "--charge-mass-g", "2.98",
                 "--barrel-length", "0.559", "--rate-rpm", "550", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    want = sf.simulate(burst=sf.Burst.from_cartridge(9.53, 838.0, 2.98, 0.559, rate_rpm=550))
    assert d["shoulder"]["peak_shoulder_force_N"] == pytest.approx(want.peak_shoulder_force, rel=1e-12)
    csv = tmp_path / "p.csv"
    csv.write_text("t (ms),pressure (MPa)\n0,0\n0.4,400\n2,0\n")
    cfg = tmp_path / "s.toml"
    cfg.write_text(f'[ammunition]\npressure = "{csv}"\nbore_diameter = 5.7\n[burst]\nrounds = 2\n')
    assert main(["simulate", "--config", str(cfg), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert len(d["shots"]) == 2
    assert main(["simulate", "--cartridge", "5.56x45-M855", "--impulse", "3"]) == 2
    assert "sets ['impulse']" in capsys.readouterr().err
    assert main(["simulate", "--pressure", str(csv)]) == 2
    assert "bore diameter" in capsys.readouterr().err
