"""ServoDyn-style control: the Bladed-style DLL interface (ROSCO), pitch handling and loose coupling.

* :mod:`.bladed`: :class:`BladedDLL`, a controller library called through ctypes like ServoDyn does.
* :mod:`.avrswap`: the ``avrSWAP`` records ServoDyn fills and reads (:class:`ServoInputs`).
* :mod:`.servodyn`: :class:`BladedInterface` (ServoDyn's DLL call sequence and outputs, :class:`BladedSettings`).
* :mod:`.pitch`: ServoDyn's pitch command and how ElastoDyn uses it.
* :mod:`.coupling`: OpenFAST's loose coupling of ServoDyn (:class:`LooseServoCoupling`).
* :mod:`.rosco`: locating ROSCO's compiled controller and checking its input file.
* :mod:`.replay`: open-loop replay of an OpenFAST output file through a DLL.

The simple variable-speed law (``VSContrl = 1``) is still :mod:`harness.controller`.
"""

from harness.physics.controller.avrswap import ServoInputs
from harness.physics.controller.bladed import BladedDLL
from harness.physics.controller.coupling import LooseServoCoupling, extrapolate_inputs, interpolate_outputs
from harness.physics.controller.errors import (
    ControllerAbort,
    ControllerError,
    ControllerLoadError,
    ControllerProtocolError,
)
from harness.physics.controller.rosco import RoscoInstall, check_discon, find_rosco, rosco_settings
from harness.physics.controller.servodyn import BladedInterface, BladedSettings, ServoOutputs

__all__ = [
    "BladedDLL",
    "BladedInterface",
    "BladedSettings",
    "ControllerAbort",
    "ControllerError",
    "ControllerLoadError",
    "ControllerProtocolError",
    "LooseServoCoupling",
    "RoscoInstall",
    "ServoInputs",
    "ServoOutputs",
    "check_discon",
    "extrapolate_inputs",
    "find_rosco",
    "interpolate_outputs",
    "rosco_settings",
]
