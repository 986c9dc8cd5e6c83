"""Side-to-side modes without aerodynamics: where the coupled model's side-to-side damping comes from.

The backends' linear models come through the registry (``Backend.linear_model``,
:mod:`harness.run.capabilities`). Each complex eigenvalue ``lambda`` of the state matrix is a mode of
frequency ``|lambda| / 2 pi`` (Hz) and damping ratio ``-Re(lambda) / |lambda|``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from harness.errors import KanewtError
from harness.run.capabilities import LinearModel
from harness.spec.cases import Case
from harness.spec.model import TurbineSpec


def _linear_model(backend: str, spec: TurbineSpec, case: Case, rotor_rpm: float, servo: bool) -> LinearModel:
    """``backend``'s linear model through the registry (:class:`harness.run.capabilities.LinearModel`)."""
    from harness.run.registry import get_backend

    fn = get_backend(backend).linear_model
    if fn is None:
        raise KanewtError(f"backend {backend} provides no linear model")
    return fn(spec, case, rotor_rpm, servo)


def ss_mode(a: np.ndarray, names: list[str]) -> dict[str, Any] | None:
    """The lowest oscillatory eigenpair of the state matrix ``a`` whose shape (the magnitudes of the
    displacement part, normalised to 1) is dominated by ``TSS1``; its ``participation`` lists the DOFs
    of shape >= 0.05."""
    n = len(names)
    lam, vec = np.linalg.eig(a)
    best = None
    for lk, vk in zip(lam, vec.T, strict=True):
        if lk.imag <= 0:
            continue
        shape = np.abs(vk[:n])
        shape = shape / shape.max()
        if names[int(np.argmax(shape))] != "TSS1":
            continue
        mode = {"frequency_hz": float(abs(lk) / (2 * math.pi)), "damping_ratio": float(-lk.real / abs(lk)),
                "participation": {nm: float(v) for nm, v in zip(names, shape, strict=True) if v >= 0.05}}
        if best is None or mode["frequency_hz"] < best["frequency_hz"]:
            best = mode
    return best


def ss_mode_with_generator(spec: TurbineSpec, case: Case, rotor_rpm: float) -> dict[str, Any] | None:
    """kane_native's side-to-side mode with ServoDyn's loads but no aerodynamics, about zero deflection at
    rotor speed ``rotor_rpm``, and the slope of the generator torque law there (``simple_vs``, N m s/rad on
    the HSS). In region 2 1/2 the torque ramp ``dT/dw_gen`` acts on the generator's speed relative to the
    nacelle, which the tower-top roll changes: a reaction torque on the nacelle that damps the roll."""
    from harness.physics.controller.simple_vs import SimpleVSController
    from harness.physics.structure import turbine_parameters

    lin = _linear_model("kane_native", spec, case, rotor_rpm, True)
    mode = ss_mode(lin.a, list(lin.dofs))
    if mode is not None:
        ctrl = SimpleVSController.from_spec(spec)
        w = abs(turbine_parameters(spec).gb_ratio) * (rotor_rpm * math.pi / 30.0)
        dw = 1e-6 * w
        mode["rotor_rpm"] = float(rotor_rpm)
        mode["gen_torque_slope_Nms"] = float((ctrl.torque(1.0, w + dw) - ctrl.torque(1.0, w - dw)) / (2 * dw))
    return mode


def modal_summary(spec: TurbineSpec, case: Case, rotor_rpm: float) -> dict[str, Any]:
    """Side-to-side modes without aerodynamics:

    * ``full_structural``: kane_native linearized about zero deflection at the case's initial rotor speed
      (structure only, no generator torque);
    * ``full_generator``, ``full_generator_region3``: with the generator torque law at ``rotor_rpm`` (the
      coupled run's mean rotor speed, region 2 1/2 for ``rated_steady``) and at the case's initial speed
      (above rated generator speed: constant torque, no damping from the generator);
      :func:`ss_mode_with_generator`;
    * ``reduced_structural``: the reduced model's closed form ``f = sqrt(k/m) / 2 pi``,
      ``zeta = c / (2 sqrt(k m))`` (its side-to-side DOF is uncoupled; ``m`` its generalized mass, kg).
    """
    from harness.physics.structure import turbine_parameters

    full = _linear_model("kane_native", spec, case, case.initial.RotSpeed, False)
    reduced = _linear_model("reduced", spec, case, case.initial.RotSpeed, False)
    if reduced.mass is None:
        raise KanewtError("the reduced backend's linear model gives no mass matrix")
    tp = turbine_parameters(spec).tower
    i_ss = reduced.dofs.index("TSS1")
    k, c, m = tp.k_ss[0, 0], tp.c_ss[0, 0], float(reduced.mass[i_ss, i_ss])
    return {
        "operating_rotor_rpm": float(rotor_rpm),
        "full_structural": ss_mode(full.a, list(full.dofs)),
        "full_generator": ss_mode_with_generator(spec, case, rotor_rpm),
        "full_generator_region3": ss_mode_with_generator(spec, case, case.initial.RotSpeed),
        "reduced_structural": {"frequency_hz": math.sqrt(k / m) / (2 * math.pi),
                               "damping_ratio": float(c / (2 * math.sqrt(k * m))), "generalized_mass_kg": m},
    }
