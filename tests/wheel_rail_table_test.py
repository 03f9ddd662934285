"""Contact tables (railss.contact.table) and the [wheel_rail] settings of the nonlinear forces
(railss.vehicle, railss.wheel_rail_settings): issue 18 items 1 and 2."""

import numpy as np
import pytest

import railss
from railss.contact.table import ContactTable, contact_table, read_contact_table
from railss.wheel_rail_settings import WheelRailSettings, wheel_rail_settings


@pytest.fixture(scope="module")
def geometry():
    return railss.contact_geometry("S1002", "60E1", r0=0.46)


def test_contact_table_of_a_geometry_round_trips_through_its_csv(geometry, tmp_path):
    table = contact_table(geometry)
    assert table.flange_clearance == geometry.y_flange
    path = table.to_csv(tmp_path / "table.csv")
    back = read_contact_table(path)
    for column in ("y", "delta_r", "angle_left", "angle_right"):
        np.testing.assert_allclose(getattr(back, column), getattr(table, column), rtol=1e-14,
                                   atol=1e-18)
    # read back, the clearance comes from the angles: the same rows as the geometry's flags
    assert back.flange_clearance == pytest.approx(geometry.y_flange, abs=1e-4)
    assert list(back.to_pandas().columns) == ["y", "delta_r", "angle_left", "angle_right"]


def test_manchester_settings_resolve_to_the_pair_table_and_keywords_win():
    settings = wheel_rail_settings("manchester")
    assert isinstance(settings, WheelRailSettings)
    assert isinstance(settings.geometry, ContactTable)
    assert settings.friction == 0.3 and settings.creep_law == "johnson-vermeulen"
    assert settings.flange_clearance == pytest.approx(0.00626, abs=1e-4)
    assert settings.source["flange_clearance"] == "table"
    override = wheel_rail_settings("manchester", friction=0.2, geometry="uniform",
                                   flange_clearance=0.008)
    assert (override.friction, override.geometry, override.flange_clearance) == (
        0.2, "uniform", 0.008)
    assert override.source["friction"] == "keyword"
    seed = wheel_rail_settings("seed")
    assert seed.friction is None and seed.geometry == "uniform"
    with pytest.raises(ValueError, match=r"^friction, flange_clearance are needed: give "
                       r"friction=, flange_clearance= or .*\[wheel_rail\]"):
        seed.require("friction", "flange_clearance")
