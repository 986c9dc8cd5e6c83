"""Bad input gives a KanewtError naming the blade, node and span."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from harness.errors import KanewtError
from harness.physics.aero.bem import BEMOptions, Stations, bem_solve
from harness.physics.aero.bem_reference import bem_solve_reference
from harness.physics.aero.errors import AeroInputError
from harness.physics.aero.polars import Polar, PolarSet
from harness.physics.aero.rotor import RotorAero, rigid_rotor_geometry
from harness.physics.inflow import SteadyWindField, WindInputError
from harness.physics.mapping import MeshMappingError, transfer_line_loads

SPAN = np.array([0.0, 5.0, 10.0, 20.0, 30.0])
FULL = Polar(
    [-180.0, -10.0, 10.0, 180.0], [0.0, -1.0, 1.2, 0.0], [0.02, 0.02, 0.03, 0.02], [0.0, 0.0, -0.05, 0.0]
)
NARROW = Polar([-5.0, 0.0, 15.0], [-0.2, 0.4, 1.5], [0.01, 0.01, 0.05], [0.0, 0.0, 0.0])
#: the compiled solve and the numpy reference (same arguments and result)
SOLVERS = {"numba": bem_solve, "numpy": bem_solve_reference}


def _rotor(polars=(FULL,), af=(0, 0, 0, 0, 0), chord=(2.0, 2.0, 1.8, 1.5, 1.0), backend="numba") -> RotorAero:
    return RotorAero(
        SPAN,
        chord,
        [10.0, 8.0, 5.0, 2.0, 0.0],
        af,
        PolarSet(list(polars)),
        hub_radius=1.5,
        options=BEMOptions(),
        out_nodes=(2, 4),
        solver=SOLVERS[backend],
    )


def _state():
    return rigid_rotor_geometry(31.5, 1.5, 0.0, 0.0, -3.0, 60.0, 0.0, 15.0, 0.0, SPAN)


def test_negative_chord_names_the_node() -> None:
    with pytest.raises(AeroInputError, match=r"node 3, span 10 m: chord must be > 0, found -1\.8 m") as err:
        _rotor(chord=(2.0, 2.0, -1.8, 1.5, 1.0))
    assert isinstance(err.value, KanewtError) and isinstance(err.value, ValueError)
    with pytest.raises(AeroInputError, match="node 2, span 5 m: chord must be > 0"):
        Stations.from_blade(SPAN, [1, 0, 1, 1, 1], [0] * 5, [0] * 5, 1.5, 3)


@pytest.mark.parametrize("backend", ["numpy", "numba"])
def test_polar_not_covering_the_angle_of_attack_names_the_node(backend: str) -> None:
    # node 4 (span 20 m) uses a table that only spans -5..15 deg; the solver visits phi up to ~90 deg
    rot = _rotor(polars=(FULL, NARROW), af=(0, 0, 0, 1, 0), backend=backend)
    with pytest.raises(AeroInputError, match=r"blade 1, node 4, span 20 m: angle of attack .* outside"):
        rot.evaluate(_state(), SteadyWindField(9.0), t=0.0)


@pytest.mark.parametrize("backend", ["numpy", "numba"])
def test_nan_velocity_names_the_node(backend: str) -> None:
    st = _state()
    vel = st.velocities.copy()
    vel[2, 3, 1] = np.nan
    bad = dataclasses.replace(st, velocities=vel)
    with pytest.raises(AeroInputError, match=r"blade 3, node 4, span 20 m: velocity is not finite"):
        _rotor(backend=backend).evaluate(bad, SteadyWindField(9.0), t=0.0)
    # the same check at the BEM level
    sta = Stations.from_blade(SPAN, [1.0] * 5, [0.0] * 5, [0] * 5, 1.5, 3)
    vx = np.full((3, 5), 8.0)
    vx[1, 2] = np.inf
    with pytest.raises(AeroInputError, match=r"blade 2, node 3, span 10 m: Vx is not finite"):
        SOLVERS[backend](vx, 30.0, 1.5 + SPAN, 0.0, sta, PolarSet([FULL]), BEMOptions())


def test_other_bad_inputs_are_reported() -> None:
    st = _state()
    rot = _rotor()
    with pytest.raises(AeroInputError, match=r"position array must have shape \(3, 5, 3\)"):
        rot.evaluate(dataclasses.replace(st, positions=st.positions[:, :4]), SteadyWindField(9.0), t=0.0)
    with pytest.raises(AeroInputError, match="shaft axis must be a finite non-zero vector"):
        rot.evaluate(dataclasses.replace(st, shaft_axis=np.zeros(3)), SteadyWindField(9.0), t=0.0)
    with pytest.raises(AeroInputError, match="airfoil index out of range"):
        _rotor(af=(0, 0, 0, 0, 3))
    with pytest.raises(AeroInputError, match="node 3, span 10 m: span must increase"):
        Stations.from_blade([0.0, 10.0, 10.0], [1.0] * 3, [0.0] * 3, [0] * 3, 1.5, 3)
    with pytest.raises(WindInputError, match="ref_height must be > 0"):
        SteadyWindField(9.0, ref_height=0.0)
    with pytest.raises(AeroInputError, match="BEM tolerance must be > 0"):
        BEMOptions(tol=0.0)
    with pytest.raises(MeshMappingError, match="line loads contain NaN"):
        transfer_line_loads(SPAN, np.full((5, 3), np.nan), np.zeros((5, 3)), [5.0, 15.0])
    with pytest.raises(MeshMappingError, match="structural element lengths"):
        transfer_line_loads(SPAN, np.zeros((5, 3)), np.zeros((5, 3)), [5.0, 15.0], struct_dr=[10.0, -1.0])
