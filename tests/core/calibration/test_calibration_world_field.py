"""World field model: closed-form dipole and reference sites."""

from __future__ import annotations

import math

import pytest

from imuscope.core.calibration import world_field
from imuscope.core.calibration.world_field import field_ned_nt, inclination_deg, total_field_gauss


@pytest.mark.parametrize("lat", [-80, -45, 0, 30, 60, 89])
def test_axial_dipole_term_matches_closed_form(lat, monkeypatch):
    g10 = world_field.GAUSS_COEFFICIENTS_NT[(1, 0)][0]
    monkeypatch.setattr(world_field, "GAUSS_COEFFICIENTS_NT", {(1, 0): (g10, 0.0)})
    north, east, down = field_ned_nt(lat, 17.0)
    phi = math.radians(lat)
    assert north == pytest.approx(-g10 * math.cos(phi), abs=1e-3)
    assert down == pytest.approx(-2 * g10 * math.sin(phi), abs=1e-3)
    assert east == pytest.approx(0.0, abs=1e-6)


# WMM-2020 total field (nT) and inclination (°) at reference sites (NOAA calculator, rounded)
SITES = [
    ("Kraków", 50.06, 19.94, 49900, 66.5),
    ("Boulder", 40.0, -105.27, 51900, 65.9),
    ("Sydney", -33.87, 151.2, 57200, -64.4),
    ("Rio de Janeiro", -22.9, -43.2, 23100, -39.5),
    ("London", 51.5, -0.12, 48900, 66.4),
]


@pytest.mark.parametrize("name,lat,lon,total_nt,incl", SITES)
def test_reference_sites_within_the_stated_accuracy(name, lat, lon, total_nt, incl):
    assert total_field_gauss(lat, lon) * 1e5 == pytest.approx(total_nt, rel=0.10)
    assert inclination_deg(lat, lon) == pytest.approx(incl, abs=6.0)


def test_bad_coordinates_raise():
    with pytest.raises(ValueError):
        total_field_gauss(95.0, 0.0)
