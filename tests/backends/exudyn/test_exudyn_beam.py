"""Exudyn backend, ``--option blades=beam``: blades as geometrically exact beams.

The beam blades are a different (higher-fidelity) discretization of the same spec: continuous mass and
stiffness, all bending modes, stiffening from the exact kinematics. They must agree with the assumed-mode
variant where the physics is the same (tower and first blade modes) and reproduce the OpenFAST parked decay's
tower motion; their own differences are reported, not hidden.
"""

from __future__ import annotations

import numpy as np
import pytest

from backends.exudyn.beam_blades import beam_sections, initial_shape
from backends.exudyn.modes import prepared_model, undamped_frequencies
from harness.physics.structure import turbine_parameters
from harness.results.reference import load_reference
from harness.run.registry import SimOptions, get_backend
from harness.spec import default_spec
from harness.spec.cases import get_case
from harness.verify.metrics import nrmse
from harness.verify.spectra import dominant_frequency

pytest.importorskip("exudyn")


def test_sections_conserve_the_blade_mass_and_orient_the_principal_axes() -> None:
    p = turbine_parameters(default_spec())
    sec = beam_sections(p, 48)
    mass = float(np.sum(sec.mass) * sec.length)
    assert mass == pytest.approx(p.blade.mass, rel=0.005)     # ElastoDyn's 17-node sum differs by < 0.5 %
    # root node frame: x_b along the span j3, y_b = Lj1 (flap direction, twisted by StrcTwst = 13.308 deg)
    axes = sec.node_axes[0]
    tw = np.deg2rad(13.308)
    assert axes[:, 0] == pytest.approx([0.0, 0.0, 1.0])
    assert axes[:, 1] == pytest.approx([np.cos(tw), -np.sin(tw), 0.0], abs=1e-9)
    assert np.all(np.diagonal(sec.stiffness, axis1=1, axis2=2) > 0)


def test_initial_shape_reproduces_elastodyn_tip_deflection() -> None:
    p = turbine_parameters(default_spec())
    q = np.array([1.89, 0.75, 0.0])                 # (F1, E1, F2): about the free decays' start
    r = np.linspace(0.0, p.blade.flex_length, 25)
    u, rot = initial_shape(p, q, r)
    assert u[-1, 0] == pytest.approx(p.blade.phi_tip @ q, rel=1e-12)
    assert u[-1, 1] == pytest.approx(p.blade.psi_tip @ q, rel=1e-12)
    assert u[-1, 2] < 0.0                                       # the centreline keeps its length
    assert np.all(rot[:, 2] == 0.0) and rot[0] == pytest.approx(np.zeros(3))


@pytest.fixture(scope="module")
def parked_frequencies():
    case = get_case("free_decay_parked")
    modal = undamped_frequencies(prepared_model(default_spec(), case))
    beam = undamped_frequencies(prepared_model(default_spec(), case, blades="beam"))
    return modal, beam


def test_beam_variant_modes_agree_with_the_modal_variant(parked_frequencies) -> None:
    """The eight lowest parked modes (tower 1 FA/SS, drivetrain-edge, flap 1 x3, edge 1 x2) within 1 % (the
    tower modes within 0.1 %); the three flap-2 modes within 3 %: the assumed-mode (Rayleigh-Ritz) blade with
    ElastoDyn's fitted polynomial shapes is stiffer in its second mode, and the 24-element beam is still
    about 1 % below its own converged value (48 elements: +1.3 %)."""
    modal, beam = parked_frequencies
    assert beam[:2] == pytest.approx(modal[:2], rel=0.001)
    assert beam[:8] == pytest.approx(modal[:8], rel=0.01)
    assert beam[8:11] == pytest.approx(modal[8:11], rel=0.03)
    assert np.all(beam[8:11] < modal[8:11])


def test_beam_variant_parked_decay() -> None:
    case = get_case("free_decay_parked").with_sim(tmax=10.0)
    res = get_backend("exudyn").simulate(default_spec(), case, SimOptions(extra={"blades": "beam"}))
    ref = load_reference("free_decay_parked")
    n = res.time.size
    assert res["OoPDefl1"][0] == pytest.approx(2.0, abs=1e-9)
    assert res["IPDefl1"][0] == pytest.approx(0.5, abs=1e-9)
    for ch in ("TTDspFA", "TTDspSS"):
        assert nrmse(res[ch], ref[ch][:n], float(np.ptp(ref[ch]))) <= 0.03, ch
    for ch in ("TTDspFA", "OoPDefl1"):
        f_b, f_r = dominant_frequency(res[ch], 0.01), dominant_frequency(ref[ch][:n], 0.01)
        assert abs(f_b - f_r) <= 0.02 * f_r, ch


def test_beam_blades_refuse_switched_off_blade_dofs() -> None:
    from harness.errors import CaseError

    case = get_case("rigid_rated_aero").with_sim(tmax=0.01)
    with pytest.raises(CaseError, match="beam blades have no modal DOFs"):
        get_backend("exudyn").simulate(default_spec(), case, SimOptions(extra={"blades": "beam"}))
