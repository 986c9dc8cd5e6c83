"""Steady wind (InflowWind WindType = 1) and the common interface: the power law V (z/H)^a along the
propagation direction, bit for bit (the aerodynamics' only steady wind since the old ``SteadyWind`` went)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from harness.errors import KanewtError
from harness.physics.inflow import SteadyWindField, WindInputError, wind_field_from_case

RNG = np.random.default_rng(7)
POINTS = np.concatenate([
    RNG.uniform([-20.0, -70.0, -5.0], [20.0, 70.0, 160.0], size=(400, 3)),
    [[0.0, 0.0, 0.0], [3.0, 1.0, -1.0], [0.0, 0.0, 90.0], [0.0, 0.0, 1e-3]],
]).reshape(4, 101, 3)


def _power_law(speed: float, ref_height: float, shear: float, direction_deg: float, points: np.ndarray
               ) -> np.ndarray:
    """The steady power-law wind written out: V (z/H)^a (zero at and below the ground) along
    (cos d, -sin d, 0)."""
    z = points[..., 2]
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = np.where(z > 0.0, z / ref_height, 0.0)
        mag = speed * ratio**shear if shear != 0.0 else np.where(z > 0.0, speed, 0.0)
    d = np.deg2rad(direction_deg)
    return mag[..., None] * np.array([np.cos(d), -np.sin(d), 0.0])


@pytest.mark.parametrize(("speed", "shear"), [(11.4, 0.0), (8.0, 0.2), (16.0, 0.14), (0.0, 0.0)])
def test_power_law_bit_for_bit_without_direction(speed: float, shear: float) -> None:
    """Bit for bit the power law at zero PropagationDir, at any time."""
    old = _power_law(speed, 90.0, shear, 0.0, POINTS)
    new = SteadyWindField(speed, ref_height=90.0, shear_exp=shear)
    for t in (0.0, 12.5, 1e4):
        assert np.array_equal(new.velocity(t, POINTS), old)


@pytest.mark.parametrize("direction", [30.0, -45.0, 180.0, 271.0])
def test_power_law_with_direction(direction: float) -> None:
    """With PropagationDir InflowWind rotates the points about (0, 0, RefHt): z' = (z - H) + H, which
    carries an absolute rounding of ~ulp(H) = 1.4e-14 m; so the velocities agree to
    |dV| <= V alpha |dz| / z, checked as 1e-13 relative for z >= 1 m and 1e-9 m/s everywhere."""
    b = _power_law(10.0, 90.0, 0.2, direction, POINTS)
    new = SteadyWindField(10.0, ref_height=90.0, shear_exp=0.2, propagation_dir_deg=direction)
    a = new.velocity(3.0, POINTS)
    high = POINTS[..., 2] >= 1.0
    np.testing.assert_allclose(a[high], b[high], rtol=1e-13, atol=1e-14)
    np.testing.assert_allclose(a, b, rtol=0.0, atol=1e-9)
    assert np.array_equal(a[POINTS[..., 2] <= 0.0], b[POINTS[..., 2] <= 0.0])


def test_power_law_and_ground() -> None:
    wind = SteadyWindField(12.0, ref_height=80.0, shear_exp=0.2)
    v = wind.velocity(0.0, [[0, 0, 80.0], [5, 3, 40.0], [0, 0, 0.0], [0, 0, -3.0]])
    assert v[0] == pytest.approx([12.0, 0.0, 0.0], abs=1e-15)
    assert v[1, 0] == pytest.approx(12.0 * 0.5**0.2, rel=1e-15)
    assert np.all(v[2:] == 0.0)
    assert np.array_equal(wind.hub_velocity(7.0), [12.0, 0.0, 0.0])


def test_propagation_direction_is_meteorological() -> None:
    """PropagationDir = +90 deg: the wind propagates towards -y."""
    v = SteadyWindField(10.0, propagation_dir_deg=90.0).hub_velocity(0.0)
    assert v == pytest.approx([0.0, -10.0, 0.0], abs=1e-14)


def test_upflow_tilts_the_wind_up() -> None:
    """VFlowAng gamma: u = V (cos gamma, 0, sin gamma) at the hub; the sheared profile is the file-frame height."""
    gamma = 8.0
    wind = SteadyWindField(10.0, ref_height=90.0, shear_exp=0.2, upflow_deg=gamma)
    g = math.radians(gamma)
    assert wind.hub_velocity(0.0) == pytest.approx([10 * math.cos(g), 0.0, 10 * math.sin(g)], abs=1e-13)
    p = np.array([20.0, 0.0, 90.0])  # in the tilted wind frame: z' = 90 - 20 sin g (RotToWind row 3)
    z_prime = 90.0 - 20.0 * math.sin(g)
    speed = 10.0 * (z_prime / 90.0) ** 0.2
    assert wind.velocity(0.0, p) == pytest.approx([speed * math.cos(g), 0.0, speed * math.sin(g)], rel=1e-13)


def test_shapes_and_describe() -> None:
    wind = wind_field_from_case("steady", speed=9.0, shear_exp=0.1, propagation_dir_deg=5.0)
    assert wind.velocity(0.0, np.zeros((3, 19, 3)) + [0, 0, 90]).shape == (3, 19, 3)
    assert wind.velocity(0.0, [0.0, 0.0, 90.0]).shape == (3,)
    info = wind.describe()
    json.dumps(info)
    assert info["type"] == "steady" and info["WindType"] == 1 and info["speed_mps"] == 9.0
    assert info["propagation_dir_deg"] == 5.0


@pytest.mark.parametrize(("kwargs", "word"), [
    ({"speed": float("nan")}, "speed"),
    ({"speed": -1.0}, "speed"),
    ({"speed": 10.0, "ref_height": 0.0}, "ref_height"),
    ({"speed": 10.0, "shear_exp": float("inf")}, "shear_exp"),
    ({"speed": 10.0, "propagation_dir_deg": "north"}, "propagation_dir_deg"),
])
def test_bad_parameters(kwargs: dict, word: str) -> None:
    with pytest.raises(WindInputError, match=word) as err:
        wind_field_from_case("steady", **kwargs)
    assert isinstance(err.value, KanewtError)


def test_bad_calls() -> None:
    wind = SteadyWindField(10.0)
    with pytest.raises(WindInputError, match=r"shape \(\.\.\., 3\)"):
        wind.velocity(0.0, np.zeros((4, 2)))
    with pytest.raises(WindInputError, match="time must be finite"):
        wind.velocity(float("nan"), [0, 0, 90])
    with pytest.raises(WindInputError, match="type must be one of"):
        wind_field_from_case("bladed", speed=10.0)
    with pytest.raises(WindInputError, match="needs a speed"):
        wind_field_from_case("steady")
    with pytest.raises(WindInputError, match="needs a file"):
        wind_field_from_case("turbsim")
    with pytest.raises(WindInputError, match="ref_length"):
        wind_field_from_case("uniform", file="x.wnd")
