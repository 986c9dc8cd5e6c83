"""The generator and its torque controller, shared by every backend: ServoDyn's simple variable-speed law.

ServoDyn ``DrvTrTrq`` with ``VSContrl = 1`` (HSS side, speeds in rad/s inside, rpm in the spec):

* region 3, ``w >= VS_RtGnSp``: ``T = VS_RtTq``;
* region 2, ``w < VS_TrGnSp``: ``T = VS_Rgn2K w^2``;
* region 2 1/2, in between: the induction-generator ramp ``T = VS_Slope (w - VS_SySp)``,

with ``VS_SySp = VS_RtGnSp / (1 + VS_SlPc/100)``, ``VS_Slope = VS_RtTq / (VS_RtGnSp - VS_SySp)`` and
``VS_TrGnSp = (VS_Slope - sqrt(VS_Slope (VS_Slope - 4 VS_Rgn2K VS_SySp))) / (2 VS_Rgn2K)`` (``VS_SySp`` if
``VS_Rgn2K = 0``), where region 2 meets the ramp. ServoDyn's simple law has no separate region 1 (the k w^2
law reaches zero torque at zero speed). The generator is on line from ``TimGenOn`` (GenTiStr = True; the
reference cases use 0). Electrical power ``GenPwr = T w GenEff``; ``VSContrl = 0`` gives zero torque.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from harness.spec.model import TurbineSpec

RPM2RADS = math.pi / 30.0
#: Units of the generator output channels (ServoDyn names).
GENERATOR_UNITS: dict[str, str] = {"GenTq": "(kN-m)", "GenPwr": "(kW)"}


@dataclass(frozen=True)
class SimpleVSController:
    rated_speed: float        # rad/s (HSS)
    rated_torque: float       # N m
    rgn2k: float              # N m / (rad/s)^2
    sync_speed: float         # rad/s
    slope: float              # N m / (rad/s)
    transition_speed: float   # rad/s
    gen_eff: float            # -
    t_on: float               # s

    @classmethod
    def from_spec(cls, spec: TurbineSpec) -> SimpleVSController:
        g = spec.generator
        rated = g.VS_RtGnSp * RPM2RADS
        k = g.VS_Rgn2K / RPM2RADS**2
        sync = rated / (1.0 + 0.01 * g.VS_SlPc)
        slope = g.VS_RtTq / (rated - sync)
        trans = sync if k == 0.0 else (slope - math.sqrt(slope * (slope - 4.0 * k * sync))) / (2.0 * k)
        return cls(rated, g.VS_RtTq, k, sync, slope, trans, g.GenEff / 100.0, g.TimGenOn)

    def torque(self, t: float, gen_speed: float) -> float:
        """Generator torque (N m) at HSS speed ``gen_speed`` (rad/s); zero before ``TimGenOn``."""
        if t < self.t_on:
            return 0.0
        return self.law_torque(gen_speed)

    def law_torque(self, gen_speed: float) -> float:
        """The torque law alone (N m) at HSS speed ``gen_speed`` (rad/s), generator on line (``DrvTrTrq``)."""
        if gen_speed >= self.rated_speed:
            return self.rated_torque
        if gen_speed < self.transition_speed:
            return self.rgn2k * gen_speed * gen_speed
        return self.slope * (gen_speed - self.sync_speed)

    def power(self, torque: float, gen_speed: float) -> float:
        """Electrical power (W): ``T w GenEff`` (the simple law cannot motor)."""
        return torque * gen_speed * self.gen_eff


def generator_outputs(torque: float, gen_speed: float, controller: SimpleVSController | None
                      ) -> dict[str, float]:
    """ServoDyn's generator channels at HSS torque ``torque`` (N m) and speed ``gen_speed`` (rad/s):
    ``GenTq = T`` (kN m) and ``GenPwr = T w GenEff`` (kW; 0 without a controller, VSContrl = 0)."""
    power = 0.0 if controller is None else controller.power(torque, gen_speed)
    return {"GenTq": torque * 1e-3, "GenPwr": power * 1e-3}


def generator_torque_fn(spec: TurbineSpec, vscontrl: int):
    """``fn(t, gen_speed_rpm) -> N m`` for the case's VSContrl (0: no torque), or None for no torque."""
    if vscontrl == 0:
        return None
    ctrl = SimpleVSController.from_spec(spec)
    return lambda t, rpm: ctrl.torque(t, rpm * RPM2RADS)
