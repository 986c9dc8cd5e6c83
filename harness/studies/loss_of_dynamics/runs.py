"""The runs of the loss-of-dynamics study: which backend, and how each differs from the baseline case.

The full study (:data:`FULL`) runs case ``rated_steady`` for 100 s: the full model, the reduced literature
model, the reduced model kicked sideways, the reduced model with the tower-top rotation restored, and
the ablations of the full model, one assumption of the reduced model at a time. The short study
(:data:`SHORT`, the default test run's gate) runs the first three for 50 s (metrics over 10..50 s: the
side-to-side damping fit drops three periods of 0.2 Hz at each end of its window).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from harness.spec.cases import Case
from harness.spec.model import TurbineSpec
from harness.verify.channels import PAPER_CHANNELS

#: Channels kept in the stored run files.
STORE_CHANNELS = PAPER_CHANNELS + ("Azimuth", "RotSpeed", "Q_TFA1", "Q_TSS1", "Q_B1F1", "RtAeroCp", "RtAeroCt",
                          "RtAeroFxh", "RtAeroMxh", "GenTq")
#: Initial side-to-side tower-top displacement of the kicked reduced run (m).
KICK_TTDSPSS = -0.05


@dataclass(frozen=True)
class Run:
    """One simulation of the study: backend, how the case and spec differ from the baseline, options."""

    key: str
    label: str
    backend: str
    dofs_off: tuple[str, ...] = ()
    extra: dict[str, str] = field(default_factory=dict)
    flat_rotor: bool = False  # ShftTilt = 0 and PreCone = 0
    initial: dict[str, float] = field(default_factory=dict)
    change: str = ""

    def case(self, base: Case) -> Case:
        case = base
        if self.dofs_off:
            case = dataclasses.replace(case, dofs={**case.dofs, **dict.fromkeys(self.dofs_off, False)})
        if self.initial:
            case = dataclasses.replace(case, initial=dataclasses.replace(case.initial, **self.initial))
        return case

    def spec(self, base: TurbineSpec) -> TurbineSpec:
        if not self.flat_rotor:
            return base
        return dataclasses.replace(
            base,
            nacelle=dataclasses.replace(base.nacelle, ShftTilt=0.0),
            rotor=dataclasses.replace(base.rotor, PreCone=(0.0,) * len(base.rotor.PreCone)),
        )


_SECOND = ("FlapDOF2", "TwFADOF2", "TwSSDOF2")
ABLATIONS: tuple[Run, ...] = (
    Run("no_gen_dof", "constant rotor speed", "kane_native", ("GenDOF",), change="GenDOF = false"),
    Run("no_yaw", "no nacelle yaw", "kane_native", ("YawDOF",), change="YawDOF = false"),
    Run("no_drivetrain", "no drivetrain torsion", "kane_native", ("DrTrDOF",), change="DrTrDOF = false"),
    Run("no_second_modes", "first modes only", "kane_native", _SECOND,
        change="FlapDOF2 = TwFADOF2 = TwSSDOF2 = false"),
    Run("no_edge", "no edge modes", "kane_native", ("EdgeDOF",), change="EdgeDOF = false"),
    Run("no_axial_shortening", "no axial shortening", "kane_native", extra={"axial_shortening": "false"},
        change="kane_native axial_shortening = false"),
    Run("no_tilt_precone", "no shaft tilt, no precone", "kane_native", flat_rotor=True,
        change="ShftTilt = 0, PreCone = 0"),
    Run("all_switchable", "all of the above", "kane_native", ("GenDOF", "YawDOF", "DrTrDOF", "EdgeDOF", *_SECOND),
        extra={"axial_shortening": "false"}, flat_rotor=True, change="every switch above at once"),
)
FULL_MODEL = Run("full", "kane_native (16 DOFs)", "kane_native", change="none (baseline)")
REDUCED = Run("reduced", "reduced literature model (5 DOFs)", "reduced", change="the literature model")
REDUCED_KICKED = Run("reduced_kicked", "reduced, initial TTDspSS = -0.05 m", "reduced",
                     initial={"TTDspSS": KICK_TTDSPSS}, change="initial TTDspSS = -0.05 m")
REDUCED_TOWER_ROTATION = Run("reduced_tower_rotation", "reduced + tower-top rotation", "reduced",
                             extra={"tower_rotation": "true"}, change="tower-top rotation restored")
MODELS: tuple[Run, ...] = (FULL_MODEL, REDUCED, REDUCED_KICKED, REDUCED_TOWER_ROTATION)


@dataclass(frozen=True)
class StudyConfig:
    """One variant of the study: its runs, the simulated time ``tmax`` (s; None: the case's), the metrics
    window (s) and where its files go (``<out_dir>/<name>.json``, ``<out_dir>/<name>/<run>.out.gz``)."""

    name: str
    variant: str
    models: tuple[Run, ...]
    ablations: tuple[Run, ...]
    window: tuple[float, float]
    tmax: float | None = None
    case_name: str = "rated_steady"

    @property
    def runs(self) -> tuple[Run, ...]:
        return self.models + self.ablations


FULL = StudyConfig("loss_of_dynamics", "full", MODELS, ABLATIONS, window=(20.0, 100.0))
SHORT = StudyConfig("loss_of_dynamics_short", "short", (FULL_MODEL, REDUCED, REDUCED_KICKED), (),
                    window=(10.0, 50.0), tmax=50.0)
