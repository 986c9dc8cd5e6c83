"""kanewt's standard output channels, in OpenFAST names: the channels of the OpenFAST reference runs
(``../shared/reference/openfast/*/<case>.out``, in their order) with the rates ``QD_*`` of all 16 DOFs.

The deck writer writes them into every deck's OutLists, the blade-node channels ``B1N<m><quantity>`` for
``m = 1 .. len(case.outputs.blade_nodes)``; a case's ``[outputs] channels`` are requested in addition, and the
deck reader returns as ``channels`` only the OutList entries that are not standard.
"""

from __future__ import annotations

from collections.abc import Iterable

_ED_CHANNELS = (
    "Azimuth RotSpeed GenSpeed NacYaw BldPitch1 OoPDefl1 IPDefl1 TipDzb1 OoPDefl2 IPDefl2 OoPDefl3 IPDefl3 "
    "TipDxb1 TipDyb1 TipDxc1 TipDyc1 TTDspFA TTDspSS TTDspTwst YawBrTDxp YawBrTDyp LSSTipVxa LSSTipPxa LSSGagVxa "
    "HSShftV RootMxc1 RootMyc1 RootMzc1 RootMxb1 RootMyb1 RootFxc1 RootFyc1 RootFzc1 RotThrust RotTorq RotPwr "
    "HSShftTq LSShftFxa YawBrFxp YawBrFyp YawBrFzp YawBrMxp YawBrMyp YawBrMzp TwrBsFxt TwrBsFyt TwrBsMxt TwrBsMyt "
    "TwrBsMzt").split()
_DOF_SUFFIXES = ("TFA1", "TFA2", "TSS1", "TSS2", "Yaw", "GeAz", "DrTr", "B1F1", "B1E1", "B1F2", "B2F1", "B2E1",
                 "B2F2", "B3F1", "B3E1", "B3F2")
_AD_CHANNELS = "RtAeroCp RtAeroCt RtAeroCq RtAeroFxh RtAeroMxh RtAeroPwr RtTSR RtVAvgxh RtSkew".split()
#: The AeroDyn quantities written at each blade output node (``B1N<m><quantity>``).
NODE_QUANTITIES = ("Alpha", "AxInd", "TnInd", "Phi", "Fx", "Fy")


def standard_outlist(n_blade_nodes: int = 9) -> tuple[str, ...]:
    """The standard channels with ``n_blade_nodes`` AeroDyn blade output nodes (``NBlOuts``, 0..9)."""
    if not 0 <= n_blade_nodes <= 9:
        raise ValueError(f"NBlOuts must be 0..9, found {n_blade_nodes}")
    return ("Wind1VelX", "Wind1VelY", "Wind1VelZ", *_ED_CHANNELS, *(f"Q_{s}" for s in _DOF_SUFFIXES),
            *(f"QD_{s}" for s in _DOF_SUFFIXES), *_AD_CHANNELS,
            *(f"B1N{m}{q}" for q in NODE_QUANTITIES for m in range(1, n_blade_nodes + 1)),
            "GenPwr", "GenTq", "BlPitchC1")


def extra_channels(names: Iterable[str], n_blade_nodes: int) -> tuple[str, ...]:
    """``names`` (OpenFAST OutList entries) that are not standard channels, each once, in their order.

    OpenFAST channel names are case-insensitive (NWTC_IO, SetOutParam routines upper-case them).
    """
    seen = {c.lower() for c in standard_outlist(n_blade_nodes)}
    out: list[str] = []
    for name in names:
        if name.lower() not in seen:
            seen.add(name.lower())
            out.append(name)
    return tuple(out)


def outlist_for(n_blade_nodes: int, channels: Iterable[str]) -> tuple[str, ...]:
    """The OutList of a deck: the standard channels, then ``channels`` not already among them."""
    return standard_outlist(n_blade_nodes) + extra_channels(channels, n_blade_nodes)


__all__ = ["NODE_QUANTITIES", "extra_channels", "outlist_for", "standard_outlist"]
