"""Random valid soils, wheels and states: every model and variant returns finite numbers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, example, given, settings
from hypothesis import strategies as st

from dynamics.branching import EXACT, Ops
from dynamics.params import Soil, Wheel
from dynamics.wheel import WHEEL_OUTPUTS, evaluate_wheel

soils = st.builds(
    Soil.from_table,
    phi_deg=st.floats(10, 50),
    c_kpa=st.floats(0, 5),
    n=st.floats(0.5, 1.6),
    k_c_table=st.floats(0, 50),
    k_phi_table=st.floats(100, 8000),
    K=st.floats(0.003, 0.05),
    K_y=st.floats(0.003, 0.05),
    density=st.floats(800, 2200),
    c1=st.floats(0.2, 0.5),
    c2=st.floats(0.0, 0.4),
    rebound_ratio=st.floats(0.0, 0.6),
    slip_sinkage=st.floats(0.0, 0.01),
)


@st.composite
def wheels(draw):
    r = draw(st.floats(0.03, 0.3))
    return Wheel(radius=r, width=draw(st.floats(0.02, 0.3)), grouser_height=draw(st.floats(0, 0.2)) * r,
                 grouser_tip_ratio=draw(st.floats(0, 0.3)))


states = st.tuples(
    st.floats(-1.0, 0.99),  # slip ratio
    st.floats(-math.pi / 2, math.pi / 2),  # slip angle
    st.floats(0.01, 1.9),  # sinkage / r
    st.floats(0.5, 200.0),  # load [N]
)


# each example builds new casadi Functions (new parameters): few examples, no shrinking, reproducible
@pytest.mark.slow
@settings(max_examples=60, deadline=None, derandomize=True, phases=[Phase.explicit, Phase.generate],
          suppress_health_check=[HealthCheck.too_slow])
@given(soil=soils, wheel=wheels(), state=states, smooth=st.booleans(), slip_sinkage=st.booleans())
# found by hypothesis 6.173: a load the wheel cannot carry sinks it to ~2r, and slip-sinkage went beyond 2r
@example(
    soil=Soil.from_table(phi_deg=29.0, c_kpa=0.0, n=1.59, k_c_table=0.0, k_phi_table=100.0, K=0.01,
                         c1=0.4, c2=0.36, rebound_ratio=0.587, slip_sinkage=0.01),
    wheel=Wheel(radius=0.099, width=0.142, grouser_height=0.0096, grouser_tip_ratio=0.12),
    state=(0.169, 0.636, 0.169, 100.6), smooth=True, slip_sinkage=True,
)
def test_outputs_are_finite(soil, wheel, state, smooth, slip_sinkage):
    s, b, z_over_r, load = state
    ops = Ops.smooth(1.0) if smooth else EXACT
    kw = dict(slip_ratio=s, slip_angle=b, ops=ops, slip_sinkage=slip_sinkage)
    runs = [
        evaluate_wheel(soil, wheel, sinkage=min(z_over_r * wheel.radius, 1.98 * wheel.radius), **kw),
        evaluate_wheel(soil, wheel, sinkage=z_over_r * wheel.radius, model="reference", **kw),
        evaluate_wheel(soil, wheel, load=load, **kw),
    ]
    for out in runs:
        for k in WHEEL_OUTPUTS:
            assert np.isfinite(out[k]), k
        assert out["bulldozing"] >= 0
        assert 0 < out["sinkage"] < wheel.diameter
        assert out["exit_angle"] <= 0 <= out["entry_angle"]
