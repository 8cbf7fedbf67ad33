import math

import pytest

from slipplan.app.compose import compose_run
from slipplan.app.config import to_run_spec
from slipplan.model.params import SlipModel
from slipplan.model.robot import PIONEER_2DX
from slipplan.model.surfaces import SURFACES


def test_table2_has_seven_surfaces_with_printed_values():
    assert len(SURFACES) == 7
    assert (SURFACES["asphalt_dry"].c1, SURFACES["asphalt_dry"].c2, SURFACES["asphalt_dry"].c3) == (
        1.2801,
        23.99,
        0.52,
    )
    assert SURFACES["ice"].c3 == 0.0


def test_peak_slip_is_where_the_burckhardt_slope_vanishes():
    for s in SURFACES.values():
        if math.isinf(s.peak_slip):
            continue
        slope = s.c1 * s.c2 * math.exp(-s.c2 * s.peak_slip) - s.c3
        assert abs(slope) < 1e-12


def test_default_wheel_load_is_half_the_weight():
    assert SlipModel().normal_force == pytest.approx(8.67 * 9.81 / 2)
    assert PIONEER_2DX.half_axle == 0.163


@pytest.mark.parametrize("name", list(SURFACES))
def test_every_surface_of_table2_is_a_config_option_with_its_values(name):
    spec = to_run_spec(compose_run([f"surface={name}"]))
    assert spec.problem.model.surface == SURFACES[name] and spec.problem.model.robot == PIONEER_2DX
