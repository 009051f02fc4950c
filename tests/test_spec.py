"""YAML specs: conversion to a Problem (SI, radians) and one-line rejection of bad input with its YAML path."""

from __future__ import annotations


import numpy as np
import pytest
import yaml

from dynamics import presets
from dynamics.errors import InputError
from dynamics.params import DEG
from planner.problem import INF, Problem
from planner.spec import SpecError, load_spec, load_spec_text, parse_spec
from planner.spec.reading import _Loader  # the YAML 1.2 float reader the specs are loaded with

BASE = """
# Rear wheel digs a flat 12 mm trench on lunar simulant.
# Second line of the comment.
name: base
soil: lunar
rover: k10-mini
trenching_wheel: rear-right
trench: {length: 1.0, stations: 11, speed: 0.03}
target: {kind: depth-width, depth: 0.012, width: 0.06, bottom_width: 0.02}
constraints:
  traction_margin_fraction: 0.05
  slip_angle_t_deg: [-60, 80]
  rate_slip_angle_t_deg: 6
  max_sinkage: 0.03
objective: {profile: 1.0, smoothness: 1e-3, energy: 0}
"""


def base() -> dict:
    return yaml.load(BASE, Loader=_Loader)


def problem_of(data: dict) -> Problem:
    return parse_spec(data, "problems/x.yaml").to_problem()


def error_of(mutate) -> str:
    d = base()
    mutate(d)
    with pytest.raises(SpecError) as info:
        problem_of(d)
    msg = str(info.value)
    assert "\n" not in msg and msg.startswith("problems/x.yaml: ")
    assert isinstance(info.value, InputError) and isinstance(info.value, ValueError)
    return msg


def test_base_spec_becomes_problem_in_si_and_radians():
    p = load_spec_text(BASE, "problems/base.yaml").to_problem()
    assert p.name == "base"
    assert p.description.startswith("Rear wheel digs") and "Second line" in p.description
    assert p.soil == presets.soil("lunar") and p.rover == presets.rover("k10-mini")
    assert p.n_stations == 11 and p.stations[0] == 0.0 and p.stations[-1] == pytest.approx(1.0)
    assert p.t[-1] == pytest.approx(1.0 / 0.03)
    c = p.constraints
    assert c.slip_angle_t.lo == pytest.approx(-60 * DEG) and c.slip_angle_t.hi == pytest.approx(80 * DEG)
    assert c.rate_slip_angle_t == pytest.approx(6 * DEG)
    assert c.traction_margin == pytest.approx(0.05 * p.rover.weight)  # fraction of weight -> newtons
    assert c.rate_slip_ratio_t == INF and c.max_torque == INF and c.max_sinkage == 0.03
    assert p.weights.smoothness == pytest.approx(1e-3)  # YAML 1.2 float, not the string '1e-3'
    assert p.sinkage_mode == "load" and p.fixed_sinkage is None


def test_default_lateral_grid_spans_the_k10_wheel_at_90_deg_plus_piles():
    p = problem_of(base())
    y = np.asarray(p.target.y)
    assert len(y) == 61
    assert y[0] == pytest.approx(-0.09) and y[-1] == pytest.approx(0.09)
    assert y[-1] > p.rover.wheel.radius + p.rover.wheel.width / 2  # wider than the wheel's reach at 90 deg


def test_grid_override_and_spacing_layout():
    d = base()
    d["target"]["grid"] = {"half_width": 0.05, "points": 21}
    d["trench"] = {"length": 0.25, "spacing": 0.1, "speed": 0.05, "start": 0.5}
    p = problem_of(d)
    assert len(p.target.y) == 21 and p.target.y[-1] == pytest.approx(0.05)
    # spacing 0.1 m over 0.25 m keeps the trench's end as the last station
    assert np.allclose(p.stations, [0.5, 0.6, 0.7, 0.75])
    assert len(p.target.z) == 4


def test_preset_with_overrides_and_explicit_values():
    d = base()
    d["soil"] = {"preset": "icra2019", "cohesion": 800, "friction_angle_deg": 32}
    d["rover"] = {"preset": "k10-mini", "mass": 5.0, "wheel": {"width": 0.06}}
    p = problem_of(d)
    assert p.soil.cohesion == 800 and p.soil.friction_angle == pytest.approx(32 * DEG)
    assert p.soil.k_phi == presets.soil("icra2019").k_phi
    assert "overridden in spec" in p.soil.source
    assert p.rover.mass == 5.0 and p.rover.wheel.width == 0.06
    assert p.rover.wheel.radius == presets.wheel("k10-mini").radius
    d["soil"] = {"friction_angle_deg": 30, "cohesion": 0, "sinkage_exponent": 1.0, "k_c": 900, "k_phi": 1.5e6,
                 "shear_modulus_x": 0.02, "shear_modulus_y": 0.02}
    assert problem_of(d).soil.k_phi == 1.5e6


def test_fixed_sinkage_testbed_spec():
    d = base()
    d["sinkage"] = {"mode": "fixed", "value": 0.015}
    d["constraints"] = {"enforce_traction": False}
    p = problem_of(d)
    assert p.sinkage_mode == "fixed" and p.fixed_sinkage == 0.015
    assert p.constraints.enforce_traction is False


@pytest.mark.parametrize("mutate, expected", [
    (lambda d: d["constraints"].update(slip_angle_t_deg=[-90, 120]),
     "constraints.slip_angle_t_deg[1] = 120: allowed [-90, 90] deg"),
    (lambda d: d["constraints"].update(slip_angle_t_deg=[40, 10]),
     "constraints.slip_angle_t_deg = [40, 10]: lower bound above upper bound"),
    (lambda d: d["constraints"].update(slip_ratio_t=[-1, 1]), "constraints.slip_ratio_t[1] = 1: allowed [-1, 1)"),
    (lambda d: d["target"].update(dept=0.01), "target.dept = 0.01: unknown key; allowed: grid, tolerance, kind, depth"),
    (lambda d: d.update(extra=1), "extra = 1: unknown key; allowed: name, description, soil"),
    (lambda d: d["target"].update(depth="deep"), "target.depth = 'deep': expected a number"),
    (lambda d: d["target"].update(depth=-0.01), "target.depth = -0.01: allowed (0, 1] m"),
    (lambda d: d["target"].update(kind="circle"), "target: kind must be one of depth-width, polyline"),
    (lambda d: d["target"].update(bottom_width=0.07), "target: bottom_width must be below width"),
    (lambda d: d["trench"].update(stations=1), "trench.stations = 1: allowed integers in [2, 5000]"),
    (lambda d: d["trench"].update(stations=2.5), "trench.stations = 2.5: expected an integer"),
    (lambda d: d["trench"].pop("speed"), "trench.speed: required key is missing"),
    (lambda d: d["trench"].update(spacing=0.1), "trench: give exactly one of stations"),
    (lambda d: d.update(trenching_wheel="middle"), "trenching_wheel = 'middle': allowed front-left"),
    (lambda d: d.update(soil="mars"), "soil.preset = 'mars': unknown preset, allowed dry-sand, icra2019"),
    (lambda d: d.update(soil={"preset": "lunar", "cohesion": -5}), "soil.cohesion = -5: allowed [0, 1e+06] Pa"),
    (lambda d: d.update(soil={"preset": "lunar", "friction_angle_deg": 95}),
     "soil.friction_angle_deg = 95: allowed (0, 90) deg"),
    (lambda d: d.update(soil={"cohesion": 3}), "soil: missing friction_angle_deg, sinkage_exponent"),
    (lambda d: d.update(rover={"preset": "k10-mini", "wheel": {"radius": -1}}),
     "rover.wheel.radius = -1: allowed (0, 2] m"),
    (lambda d: d.update(rover={"preset": "k10-mini", "mass": 0}), "rover.mass = 0: allowed (0, 10000] kg"),
    (lambda d: d.update(sinkage={"mode": "fixed"}), "sinkage: mode fixed needs a value [m]"),
    (lambda d: d.update(sinkage={"mode": "fixed", "value": 0.2}),
     "sinkage.value = 0.2: allowed (0, 0.096) m (below the wheel diameter)"),
    (lambda d: d.update(sinkage={"mode": "load", "value": 0.01}), "sinkage: value is only used with mode fixed"),
    (lambda d: d["constraints"].update(traction_margin=1.0),
     "constraints: give traction_margin [N] or traction_margin_fraction, not both"),
    (lambda d: d["constraints"].update(enforce_traction=False),
     "constraints: a traction margin has no effect with enforce_traction: false"),
    (lambda d: d["constraints"].update(enforce_traction="no"),
     "constraints.enforce_traction = 'no': expected true or false"),
    (lambda d: d.update(solver={"max_itr": 5}), "solver.max_itr = 5: unknown key; allowed: model, sharpness"),
    (lambda d: d.update(trench_model="text"), "trench_model = 'text': allowed reference or paper"),
    (lambda d: d.update(target={"kind": "polyline", "points": [[0, 0], [-0.01, -0.01]]}),
     "target.points = [[0, 0], [-0.01, -0.01]]: y must increase strictly"),
    (lambda d: d.update(target={"kind": "depth-ramp", "depth_start": 0.01, "depth_end": 0.02, "width": 0.05,
                                "grid": {"pts": 3}}), "target.grid.pts = 3: unknown key; allowed: half_width, points"),
    (lambda d: d.update(target={"kind": "ramp", "depth_start": 0.01, "depth_end": 0.02, "width": 0.05}),
     "target.kind = 'ramp': renamed to 'depth-ramp'"),
])
def test_bad_values_are_rejected_with_yaml_path_and_reason(mutate, expected):
    assert expected in error_of(mutate)


def test_missing_file_empty_file_and_broken_yaml_are_one_line_errors(tmp_path):
    with pytest.raises(SpecError, match="no such spec file"):
        load_spec(tmp_path / "absent.yaml")
    f = tmp_path / "empty.yaml"
    f.write_text("# nothing\n")
    with pytest.raises(SpecError, match="empty spec"):
        load_spec(f)
    f.write_text("soil: [lunar,\n")
    with pytest.raises(SpecError, match="invalid YAML") as info:
        load_spec(f)
    assert "\n" not in str(info.value)
    f.write_text("- 1\n- 2\n")
    with pytest.raises(SpecError, match="expected a mapping"):
        load_spec(f)


def test_name_defaults_to_the_file_stem(tmp_path):
    d = base()
    d.pop("name")
    f = tmp_path / "my-trench.yaml"
    f.write_text(yaml.safe_dump(d))
    assert load_spec(f).to_problem().name == "my-trench"


def test_duplicate_keys_are_rejected_with_their_line():
    text = BASE + "soil: toyoura\n"
    with pytest.raises(SpecError, match=r"line \d+ invalid YAML: duplicate key 'soil'"):
        load_spec_text(text, "problems/x.yaml")


from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

#: (YAML path, allowed lo, allowed hi) of numeric fields, and a value outside on either side.
RANGED = [
    (("constraints", "slip_angle_t_deg", 0), -90.0, 90.0),
    (("constraints", "slip_ratio_d", 1), -1.0, 1.0),
    (("trench", "speed"), 0.0, 10.0),
    (("trench", "length"), 0.0, 100.0),
    (("target", "depth"), 0.0, 1.0),
    (("target", "width"), 0.0, 2.0),
    (("constraints", "max_sinkage"), 0.0, 2.0),
]


@settings(max_examples=40, deadline=None)
@given(case=st.sampled_from(RANGED), side=st.sampled_from([-1, 1]), excess=st.floats(1e-3, 1e3))
def test_any_out_of_range_value_names_its_path(case, side, excess):
    path, lo, hi = case
    value = (lo - excess) if side < 0 else (hi + excess)
    d = base()
    if isinstance(path[-1], int):  # one end of a [lo, hi] pair
        block, name, i = path
        pair = [-0.5, 0.5] if "ratio" in name else [-60.0, 80.0]
        pair[i] = value
        d[block][name] = pair
        where = f"{block}.{name}[{i}]"
    else:
        block, name = path
        d[block][name] = value
        where = f"{block}.{name}"
    with pytest.raises(SpecError) as info:
        problem_of(d)
    assert str(info.value).startswith(f"problems/x.yaml: {where} = ")
    assert "allowed" in str(info.value)


def test_trench_model_key_selects_the_reading_default_reference():
    from dynamics.trench import DEFAULT_TRENCH_MODEL

    assert problem_of(base()).trench_model == DEFAULT_TRENCH_MODEL == "reference"
    d = base()
    d["trench_model"] = "paper"
    p = problem_of(d)
    assert p.trench_model == "paper" and p.to_dict()["trench_model"] == "paper"
    from planner.schedule.evaluation import stage_key

    assert stage_key(p, exact=True).trench_model == "paper"  # the exact verification uses the chosen reading


def test_a_task_spec_is_not_a_single_pass_spec():
    with pytest.raises(SpecError, match=r"task = 'ramp': a multi-pass task spec; load it with planner.tasks"):
        parse_spec({"task": "ramp", "soil": "lunar"}, "t.yaml")
