"""The user's flight, error budget and engagement (inputs/flight.py): bad values are
named, the ranges parsed and bounded."""
import math

import pytest

import shoulderfire as sf
from shoulderfire.inputs.ammunition import Bullet
from shoulderfire.inputs.flight import Engagement, ErrorBudget, Flight

pytest.importorskip("py_ballisticcalc")


def test_bad_flight_inputs_name_the_field():
    for kw, field in [({"sight_height": 1.5}, "sight_height"), ({"sight_height": -0.01}, "sight_height"),
                      ({"zero_range": 0.0}, "zero_range"), ({"zero_range": -100.0}, "zero_range"),
                      ({"crosswind": math.nan}, "crosswind"), ({"bullet": "9mm-unknown"}, "bullet"),
                      ({"temperature": 200.0}, "temperature")]:
        with pytest.raises(sf.InputError, match=field):
            Flight(**kw)
    for kw, field in [({"bc": 0.0}, "bc"), ({"bc": -0.2}, "bc"), ({"bc": 300.0}, "bc"),
                      ({"drag_table": "G99"}, "drag_table"), ({"diameter": 0.0}, "diameter")]:
        with pytest.raises(sf.InputError, match=field):
            Bullet(**{"mass": 0.004, "diameter": 0.0057, "drag_table": "G7", "bc": 0.15, **kw})
    with pytest.raises(sf.InputError, match="ranges"):
        Flight().table([-100.0, 200.0], 915.0)
    with pytest.raises(sf.InputError, match="ranges"):
        Flight().table([0.0], 915.0)
    slow = Bullet(mass=0.008, diameter=0.009, drag_table="G1", bc=0.05)
    with pytest.raises(sf.InputError, match="zero_range"):  # a slow, draggy bullet cannot reach 2.5 km
        Flight(bullet=slow, zero_range=2500.0).table([100.0], 250.0)
    with pytest.raises(sf.InputError, match="ranges"):
        Flight(bullet=slow, zero_range=100.0).table([2900.0], 250.0)
    with pytest.raises(sf.InputError, match="target"):
        sf.Target.named("prone-man")
    with pytest.raises(sf.InputError, match="aim_sd_mrad"):
        ErrorBudget(aim_sd_mrad=-1.0)
    with pytest.raises(sf.InputError, match="sights"):
        Engagement(sights="holdover")
