"""Expected local geomagnetic field from latitude/longitude: a low-degree spherical-harmonic model.

The Gauss coefficients are IGRF-13's main field for epoch 2020.0, degrees n ≤ 3 only (15 of the
model's 195; the public IGRF/WMM table). Secular variation is ignored (≈ 0.1–0.2 % per year in
total field), the Earth is a sphere of radius 6371.2 km and latitude is treated as geocentric.

Accuracy (stated, and checked in the tests against WMM values at reference sites): the n ≤ 3
truncation leaves the crustal and higher core terms out, so the total field is typically within
±5 % of the full model, worst about ±10 % (South Atlantic anomaly). That is enough to tell a good
compass calibration (field strength within a few % of the local one) from a distorted one, but
for precise work enter the value from NOAA's calculator (``--field-gauss``).
"""

from __future__ import annotations

import math

import numpy as np

MODEL_NAME = "IGRF-13 2020.0, degree ≤ 3"
# (n, m): (g, h) in nT
GAUSS_COEFFICIENTS_NT = {
    (1, 0): (-29404.8, 0.0),
    (1, 1): (-1450.9, 4652.5),
    (2, 0): (-2499.6, 0.0),
    (2, 1): (2982.0, -2991.6),
    (2, 2): (1677.0, -734.6),
    (3, 0): (1363.2, 0.0),
    (3, 1): (-2381.2, -82.1),
    (3, 2): (1236.2, 241.9),
    (3, 3): (525.7, -543.4),
}
NT_PER_GAUSS = 1.0e5


def _schmidt(n: int, m: int, theta: float) -> float:
    """Schmidt semi-normalised associated Legendre function P_n^m(cos θ), no Condon–Shortley phase."""
    x, s = math.cos(theta), math.sin(theta)
    table = {
        (1, 0): x,
        (1, 1): s,
        (2, 0): 1.5 * x * x - 0.5,
        (2, 1): math.sqrt(3.0) * x * s,
        (2, 2): math.sqrt(3.0) / 2.0 * s * s,
        (3, 0): 0.5 * x * (5.0 * x * x - 3.0),
        (3, 1): math.sqrt(6.0) / 4.0 * s * (5.0 * x * x - 1.0),
        (3, 2): math.sqrt(15.0) / 2.0 * x * s * s,
        (3, 3): math.sqrt(10.0) / 4.0 * s**3,
    }
    return table[(n, m)]


def field_ned_nt(latitude_deg: float, longitude_deg: float, max_degree: int = 3) -> np.ndarray:
    """Field at the surface as (north X, east Y, down Z) in nT."""
    if not -90.0 <= latitude_deg <= 90.0 or not -360.0 <= longitude_deg <= 360.0:
        raise ValueError(f"latitude {latitude_deg}° / longitude {longitude_deg}° out of range")
    theta = math.radians(90.0 - latitude_deg)
    theta = min(max(theta, 1e-9), math.pi - 1e-9)  # the east term divides by sin θ
    lam = math.radians(longitude_deg)
    step = 1e-6
    north = east = down = 0.0
    for (n, m), (g, h) in GAUSS_COEFFICIENTS_NT.items():
        if n > max_degree:
            continue
        cos_ml, sin_ml = math.cos(m * lam), math.sin(m * lam)
        p = _schmidt(n, m, theta)
        dp = (_schmidt(n, m, theta + step) - _schmidt(n, m, theta - step)) / (2 * step)
        north += (g * cos_ml + h * sin_ml) * dp
        east += m * (g * sin_ml - h * cos_ml) * p / math.sin(theta)
        down -= (n + 1) * (g * cos_ml + h * sin_ml) * p
    return np.array([north, east, down])


def field_enu_gauss(latitude_deg: float, longitude_deg: float) -> np.ndarray:
    """Expected field as an ENU vector (East, North, Up), gauss."""
    north, east, down = field_ned_nt(latitude_deg, longitude_deg)
    return np.array([east, north, -down]) / NT_PER_GAUSS


def total_field_gauss(latitude_deg: float, longitude_deg: float) -> float:
    """Expected total field strength |B|, gauss (what the calibration's field_gauss should be)."""
    return float(np.linalg.norm(field_enu_gauss(latitude_deg, longitude_deg)))


def inclination_deg(latitude_deg: float, longitude_deg: float) -> float:
    """Dip angle, degrees, positive when the field points down (northern hemisphere)."""
    north, east, down = field_ned_nt(latitude_deg, longitude_deg)
    return float(math.degrees(math.atan2(down, math.hypot(north, east))))
