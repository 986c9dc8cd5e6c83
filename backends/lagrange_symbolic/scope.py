"""What the symbolic backends simulate: the structure alone (the registry's ``scope`` capability,
:class:`harness.run.capabilities.SimulationScope`; reasons in :mod:`backends.lagrange_symbolic.simulate`).

A module of its own so that registering the backends does not import the numeric model.
"""

from __future__ import annotations

from harness.run.capabilities import SimulationScope

#: What the symbolic backends simulate: the structure alone (module docstring).
SCOPE = SimulationScope(
    no_aerodynamics="the symbolic backends simulate the structure only: AeroDyn's blade loads are not coupled "
                    "to the derived equations (run it with kane_native or exudyn, or switch [aero] off)",
    no_controller_dll="the symbolic backends substitute a constant blade pitch into the derived equations and "
                      "simulate the structure only, so a DLL's time-varying pitch and torque commands have no "
                      "input to act on (run it with kane_native)")
