import math

import pytest

from slipplan.model.params import SlipModel
from slipplan.model.robot import PIONEER_2DX
from slipplan.model.surfaces import SURFACES, get_surface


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


def test_unknown_surface_names_the_allowed_ones():
    with pytest.raises(KeyError, match="asphalt_dry"):
        get_surface("gravel")
