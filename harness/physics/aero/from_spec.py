"""Building the shared aerodynamics from a turbine spec and a case (used by every backend): the BEM rotor and
the wind field of InflowWind (:mod:`harness.physics.inflow`)."""

from __future__ import annotations

import numpy as np

from harness.physics.aero.bem import BEMOptions
from harness.physics.aero.polars import Polar, PolarSet
from harness.physics.aero.rotor import RotorAero
from harness.physics.inflow import TurbSimField, WindField, wind_field_from_case
from harness.spec.cases import Case
from harness.spec.model import TurbineSpec


def bem_options_from_spec(spec: TurbineSpec) -> BEMOptions:
    """AeroDyn switches of the spec (``[aero]``); the root-finder tolerance is at most 1e-10."""
    a = spec.aero
    return BEMOptions(tip_loss=a.TipLoss, hub_loss=a.HubLoss, tan_ind=a.TanInd, ai_drag=a.AIDrag,
                      ti_drag=a.TIDrag, skew_correction=a.Skew_Mod == 1, use_cm=a.UseBlCm,
                      tol=min(a.IndToler, 1e-10))


def aero_centre_offsets(spec: TurbineSpec) -> np.ndarray:
    """The AeroDyn blade's aerodynamic-centre offsets (N, 2): ``BlCrvAC`` (out of plane, positive downwind)
    and ``BlSwpAC`` (in plane, positive opposite to the rotation), m, at zero pitch (AeroDyn_IO.f90
    ReadBladeInputs; AeroDyn.f90 Init_u places the nodes there)."""
    ab = spec.aero_blade
    return np.column_stack([np.asarray(ab.BlCrvAC, dtype=float), np.asarray(ab.BlSwpAC, dtype=float)])


def rotor_aero_from_spec(spec: TurbineSpec, case: Case | None = None) -> RotorAero:
    """The AeroDyn-style BEM rotor of ``spec``: its aerodynamic nodes (with the aerodynamic-centre offsets
    ``BlCrvAC``, ``BlSwpAC`` and the curvature angle ``BlCrvAng``), airfoils and air density; the node
    channels ``B1N<m>...`` are the case's ``[outputs] blade_nodes`` (AeroDyn's ``BlOutNd``; none without a
    case)."""
    ab = spec.aero_blade
    polars = PolarSet([Polar(af.alpha, af.cl, af.cd, af.cm, name=af.name) for af in spec.airfoils])
    nodes = () if case is None else case.outputs.blade_nodes
    if case is not None:
        case.outputs.check_turbine(spec, f"case {case.name!r}")
    return RotorAero(span=ab.BlSpn, chord=ab.BlChord, twist_deg=ab.BlTwist,
                     af_index=np.asarray(ab.BlAFID, dtype=int) - 1, polars=polars, hub_radius=spec.rotor.HubRad,
                     n_blades=spec.rotor.NumBl, rho=spec.environment.AirDens,
                     options=bem_options_from_spec(spec), out_nodes=nodes, offsets=aero_centre_offsets(spec),
                     curve_deg=ab.BlCrvAng)


def wind_from_case(case: Case, spec: TurbineSpec) -> WindField:
    """The case's InflowWind field (``[wind]``: steady ``WindType = 1``, uniform file 2, TurbSim full field 3).

    The reference height is ``Wind.reference_height(spec)`` (RefHt / RefHt_Uni: the case's ``ref_height``,
    by default the turbine's hub height; a TurbSim file's is its own ``z_hub``). A TurbSim grid must cover the
    rotor disk (radius ``TipRad`` about the hub height, :meth:`TurbSimField.check_covers`) over the whole record
    ``sim.tmax``: InflowWind stops with a fatal error at the first point outside it, so kanewt refuses the
    file before the run.

    Raises:
        WindFileError: (a :class:`~harness.errors.KanewtError`) the wind file is unreadable, malformed or does not
            cover the rotor; the message names the file.
        WindInputError: a bad wind parameter.
    """
    w = case.wind
    field = wind_field_from_case(w.type, file=w.path, speed=w.speed, shear_exp=w.shear_exp,
                                 ref_height=w.reference_height(spec) or spec.hub_height, ref_length=w.ref_length,
                                 propagation_dir_deg=w.direction_deg, base_dir=case.base_dir)
    if isinstance(field, TurbSimField):
        field.check_covers(spec.rotor.TipRad, spec.hub_height, tmax=case.sim.tmax)
    return field
