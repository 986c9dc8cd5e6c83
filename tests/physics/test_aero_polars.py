"""Airfoil tables: exact vectorised linear interpolation on the union alpha grid."""

from __future__ import annotations

import numpy as np
import pytest
from test_aero_data import AIRFOILS, NREL5MW, needs_shared, nrel5mw_polars, read_polar_table

from harness.errors import KanewtError
from harness.physics.aero.errors import AeroInputError
from harness.physics.aero.polars import Polar, PolarSet, wrap_angle


@needs_shared
def test_union_grid_lookup_reproduces_each_table_exactly() -> None:
    ps = nrel5mw_polars()
    rng = np.random.default_rng(3)
    alpha_deg = np.concatenate([rng.uniform(-180.0, 180.0, 400), np.arange(-180.0, 180.0, 0.5)])
    for i, name in enumerate(AIRFOILS):
        tab = read_polar_table(NREL5MW / "Airfoils" / f"{name}.dat")
        cl, cd, cm = ps.lookup(np.full(alpha_deg.size, i), np.deg2rad(alpha_deg))
        for got, col in ((cl, 1), (cd, 2), (cm, 3)):
            want = np.interp(alpha_deg, tab[:, 0], tab[:, col])
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)


@needs_shared
def test_each_node_uses_its_own_airfoil_in_one_call() -> None:
    ps = nrel5mw_polars()
    af = np.array([[0, 3, 7], [7, 6, 2]])
    alpha = np.deg2rad(np.array([[5.0, 5.0, 5.0], [-3.2, 12.7, 90.0]]))
    cl, cd, _ = ps.lookup(af, alpha)
    for idx in np.ndindex(af.shape):
        tab = read_polar_table(NREL5MW / "Airfoils" / f"{AIRFOILS[af[idx]]}.dat")
        assert cl[idx] == pytest.approx(np.interp(np.rad2deg(alpha[idx]), tab[:, 0], tab[:, 1]), abs=1e-12)
        assert cd[idx] == pytest.approx(np.interp(np.rad2deg(alpha[idx]), tab[:, 0], tab[:, 2]), abs=1e-12)
    assert cl[0, 0] == 0.0 and cd[0, 0] == 0.5  # Cylinder1: pure drag


def test_angles_are_wrapped_into_minus_pi_pi() -> None:
    ps = PolarSet([Polar([-180, 0, 180], [0.0, 1.0, 0.0], [0.1, 0.2, 0.1], [0, 0, 0])])
    a = np.array([0.3, -2.0, 3.0])
    for shift in (2 * np.pi, -4 * np.pi):
        np.testing.assert_allclose(ps.lookup(0, a + shift)[0], ps.lookup(0, a)[0], atol=1e-12)
    np.testing.assert_allclose(wrap_angle([np.pi, -np.pi, 3 * np.pi / 2]), [-np.pi, -np.pi, -np.pi / 2])


def test_partial_table_gives_nan_and_a_coverage_error_naming_the_node() -> None:
    ps = PolarSet(
        [
            Polar([-180, 180], [0, 0], [1, 1], [0, 0]),
            Polar([-10, 0, 10], [-1.0, 0.0, 1.0], [0.01] * 3, [0] * 3),
        ]
    )
    cl, _, _ = ps.lookup([1, 1, 0], np.deg2rad([5.0, 25.0, 25.0]))
    assert cl[0] == pytest.approx(0.5)
    assert np.isnan(cl[1]) and cl[2] == 0.0
    with pytest.raises(
        AeroInputError, match=r"blade 2, node 3, span 7 m: angle of attack 25\.000 deg outside"
    ):
        ps.check_coverage(
            [[0, 0, 1], [0, 0, 1]], np.deg2rad([[0, 0, 0], [0, 0, 25.0]]), spans=[1.0, 4.0, 7.0]
        )


@pytest.mark.parametrize(
    ("args", "msg"),
    [
        (([0, 0, 1], [0, 1, 2], [0, 0, 0], [0, 0, 0]), "strictly increasing"),
        (([0, 1], [0, 1, 2], [0, 0], [0, 0]), "column cl has 3 rows"),
        (([0, 1], [0, np.nan], [0, 0], [0, 0]), "NaN"),
    ],
)
def test_bad_polars_are_rejected(args, msg) -> None:
    with pytest.raises(AeroInputError, match=msg) as err:
        Polar(*args, name="bad")
    assert isinstance(err.value, KanewtError)
    assert "airfoil 'bad'" in str(err.value)
