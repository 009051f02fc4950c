"""Parameter objects: SI conversion of table values, validation naming the field and range."""

import dataclasses
import math
import pickle

import pytest

from dynamics import presets
from dynamics.errors import ParameterError
from dynamics.params import DEG, Wheel, check_state


def test_table_i_preset_in_si():
    s = presets.soil("icra2019")
    assert s.friction_angle == pytest.approx(29 * DEG)
    assert s.cohesion == 0.0
    assert s.k_c == pytest.approx(900.0)  # 0.9 kN/m^(n+1)
    assert s.k_phi == pytest.approx(1523.4e3)
    assert s.shear_modulus_x == pytest.approx(0.025)
    w = presets.wheel("k10-mini")
    assert (w.radius, w.width, w.grouser_height, w.grouser_fill) == pytest.approx((0.048, 0.05, 0.005, 0.1))


def test_at_least_four_published_soils_with_sources():
    assert len(presets.SOILS) >= 4
    for name, s in presets.SOILS.items():
        assert s.name == name and s.source, name


def test_k10_mini_rover_carries_about_10_newton_per_wheel():
    r = presets.rover("k10-mini")
    assert r.weight / 4 == pytest.approx(10.0, rel=1e-6)


@pytest.mark.parametrize(
    "make, field",
    [
        (lambda: Wheel(radius=-0.01, width=0.05), "wheel.radius"),
        (lambda: Wheel(radius=0.05, width=0.05, grouser_height=0.04), "wheel.grouser_height"),
        (lambda: presets.soil("icra2019").replace(friction_angle=90 * DEG), "friction_angle"),
        (lambda: presets.soil("icra2019").replace(cohesion=-1.0), "cohesion"),
        (lambda: presets.soil("icra2019").replace(shear_modulus_x=0.0), "shear_modulus_x"),
    ],
)
def test_impossible_values_name_field_and_range(make, field):
    with pytest.raises(ParameterError) as e:
        make()
    msg = str(e.value)
    assert field in msg and "allowed" in msg and "\n" not in msg


def test_a_bound_set_by_another_field_says_which():
    rover = presets.rover("k10-mini")
    big = Wheel(radius=0.5, width=rover.wheel.width)  # a 1 m wheel under a 0.3 m wheelbase
    with pytest.raises(ParameterError) as e:
        dataclasses.replace(rover, wheel=big)
    msg = str(e.value)
    assert msg.startswith("rover.wheelbase = ") and "allowed [1, 20] m (the lower bound is the wheel's diameter" in msg
    assert "\n" not in msg


def test_state_checks():
    w = presets.wheel("k10-mini")
    check_state(w, sinkage=0.01, slip_ratio=-1.0, slip_angle=math.pi / 2, load=10.0)
    for kw, field in [({"sinkage": 2 * w.radius}, "sinkage"), ({"slip_ratio": 1.0}, "slip_ratio"),
                      ({"slip_angle": 91 * DEG}, "slip_angle"), ({"load": 0.0}, "load")]:
        with pytest.raises(ParameterError, match=field):
            check_state(w, **kw)


def test_degrees_are_printed_in_degrees():
    with pytest.raises(ParameterError, match=r"95 deg .*\(0, 90\) deg"):
        presets.soil("icra2019").replace(friction_angle=95 * DEG)


def test_unknown_preset_lists_allowed_names():
    with pytest.raises(presets.UnknownPreset, match="icra2019"):
        presets.soil("moon-dust")


def test_parameters_are_immutable_and_picklable():
    s = presets.soil("lunar")
    with pytest.raises(Exception):
        s.cohesion = 5.0  # type: ignore[misc]
    assert pickle.loads(pickle.dumps(presets.rover("k10-mini"))) == presets.rover("k10-mini")
    assert hash(s) == hash(pickle.loads(pickle.dumps(s)))
