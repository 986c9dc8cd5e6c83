"""Building the shared aerodynamics from a turbine spec and a case (used by every backend): the BEM rotor and
the wind field of InflowWind (:mod:`harness.physics.inflow`)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from harness.physics.aero.bem import BEMOptions
from harness.physics.aero.polars import Polar, PolarSet
from harness.physics.aero.rotor import RotorAero
from harness.physics.aero.rotor_outputs import AD_OUT_NODES
from harness.physics.inflow import TurbSimField, WindField, wind_field_from_case
from harness.spec.cases import Case
from harness.spec.model import TurbineSpec
from harness.spec.validate import check_aero_centre_offsets


def bem_options_from_spec(spec: TurbineSpec) -> BEMOptions:
    """AeroDyn switches of the spec (``[aero]``); the root-finder tolerance is at most 1e-10."""
    a = spec.aero
    return BEMOptions(tip_loss=a.TipLoss, hub_loss=a.HubLoss, tan_ind=a.TanInd, ai_drag=a.AIDrag,
                      ti_drag=a.TIDrag, skew_correction=a.Skew_Mod == 1, use_cm=a.UseBlCm,
                      tol=min(a.IndToler, 1e-10))


def rotor_aero_from_spec(spec: TurbineSpec, out_nodes: Sequence[int] = AD_OUT_NODES) -> RotorAero:
    """The AeroDyn-style BEM rotor of ``spec``: its aerodynamic nodes, airfoils and air density; ``out_nodes``
    are the 1-based AeroDyn nodes of the ``B1N{m}...`` channels (AeroDyn ``BlOutNd``; a case's
    ``[outputs] blade_nodes``).

    Raises :class:`~harness.errors.SpecError` when the AeroDyn blade has aerodynamic-centre offsets
    (``BlCrvAC``, ``BlSwpAC``, ``BlCrvAng``), which this aerodynamics does not model yet.
    """
    check_aero_centre_offsets(spec, f"turbine {spec.name!r}")
    ab = spec.aero_blade
    polars = PolarSet([Polar(af.alpha, af.cl, af.cd, af.cm, name=af.name) for af in spec.airfoils])
    return RotorAero(span=ab.BlSpn, chord=ab.BlChord, twist_deg=ab.BlTwist,
                     af_index=np.asarray(ab.BlAFID, dtype=int) - 1, polars=polars, hub_radius=spec.rotor.HubRad,
                     n_blades=spec.rotor.NumBl, rho=spec.environment.AirDens,
                     options=bem_options_from_spec(spec), out_nodes=out_nodes)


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
