"""Building the shared aerodynamics from a turbine spec and a case (used by every backend)."""

from __future__ import annotations

import numpy as np

from harness.errors import CaseError
from harness.physics.aero.bem import BEMOptions
from harness.physics.aero.polars import Polar, PolarSet
from harness.physics.aero.rotor import RotorAero
from harness.physics.aero.wind import SteadyWind
from harness.spec.cases import Case
from harness.spec.model import TurbineSpec
from harness.spec.validate import check_aero_centre_offsets


def bem_options_from_spec(spec: TurbineSpec) -> BEMOptions:
    """AeroDyn switches of the spec (``[aero]``); the root-finder tolerance is at most 1e-10."""
    a = spec.aero
    return BEMOptions(tip_loss=a.TipLoss, hub_loss=a.HubLoss, tan_ind=a.TanInd, ai_drag=a.AIDrag,
                      ti_drag=a.TIDrag, skew_correction=a.Skew_Mod == 1, use_cm=a.UseBlCm,
                      tol=min(a.IndToler, 1e-10))


def rotor_aero_from_spec(spec: TurbineSpec) -> RotorAero:
    """The AeroDyn-style BEM rotor of ``spec``: its aerodynamic nodes, airfoils and air density.

    Raises :class:`~harness.errors.SpecError` when the AeroDyn blade has aerodynamic-centre offsets
    (``BlCrvAC``, ``BlSwpAC``, ``BlCrvAng``), which this aerodynamics does not model yet.
    """
    check_aero_centre_offsets(spec, f"turbine {spec.name!r}")
    ab = spec.aero_blade
    polars = PolarSet([Polar(af.alpha, af.cl, af.cd, af.cm, name=af.name) for af in spec.airfoils])
    return RotorAero(span=ab.BlSpn, chord=ab.BlChord, twist_deg=ab.BlTwist,
                     af_index=np.asarray(ab.BlAFID, dtype=int) - 1, polars=polars, hub_radius=spec.rotor.HubRad,
                     n_blades=spec.rotor.NumBl, rho=spec.environment.AirDens,
                     options=bem_options_from_spec(spec))


def wind_from_case(case: Case) -> SteadyWind:
    """The case's steady wind (InflowWind WindType 1, reference height 90 m)."""
    w = case.wind
    if w.type != "steady":
        raise CaseError(f"case {case.name!r}: wind.type = {w.type!r} is not wired into the aerodynamics yet "
                        "(harness.physics.inflow.wind_field_from_case builds the field)")
    return SteadyWind(speed=w.speed, ref_height=90.0, shear_exp=w.shear_exp, propagation_dir_deg=w.direction_deg)
