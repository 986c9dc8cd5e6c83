"""AeroDyn output channels and units produced by :class:`harness.physics.aero.rotor_outputs.RotorResult`,
shared by every backend that writes them."""

from __future__ import annotations

#: Rotor channels (AeroDyn names and units).
ROTOR_UNITS: dict[str, str] = {
    "RtAeroCp": "(-)", "RtAeroCt": "(-)", "RtAeroCq": "(-)", "RtAeroFxh": "(N)", "RtAeroMxh": "(N-m)",
    "RtAeroPwr": "(W)", "RtTSR": "(-)", "RtVAvgxh": "(m/s)", "RtSkew": "(deg)",
}
#: Per-node channel suffixes ``B1N{m}<suffix>`` and their units.
NODE_UNITS: dict[str, str] = {"Alpha": "(deg)", "AxInd": "(-)", "TnInd": "(-)", "Phi": "(deg)", "Fx": "(N/m)",
                              "Fy": "(N/m)"}


def aero_output_units(n_nodes: int, blades: tuple[int, ...] = (1,)) -> dict[str, str]:
    """Units of the rotor channels and of the node channels of ``blades`` (1-based) at ``n_nodes`` output
    nodes (``B1N1`` .. ``B1N<n_nodes>``, AeroDyn's ``NBlOuts``)."""
    units = dict(ROTOR_UNITS)
    for k in blades:
        for m in range(1, n_nodes + 1):
            for name, unit in NODE_UNITS.items():
                units[f"B{k}N{m}{name}"] = unit
    return units
