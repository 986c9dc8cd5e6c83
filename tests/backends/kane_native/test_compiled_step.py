"""kane_native's compiled loose-coupling step (``kernel = "compiled"``, the default) against the numpy path
(``kernel = "python"``): every output channel of a short run equal to 1e-10 of the channel's largest magnitude.

The kernels sum some terms in another order (and the BEM iterations start from warm starts that differ in the
last bits), so the two agree to rounding, not bit for bit; a flaw in any compiled piece (node motion, wind,
BEM, load mapping, ServoDyn's coupling, the ABM4 step, the outputs) moves some channel by far more.
Cases: rated_steady (steady wind, simple VS law), free_decay_parked (no aerodynamics), the shared ROSCO case
rosco_16ms (Bladed DLL; skipped without ROSCO or ../shared) and turb_8ms_vs (TurbSim field; skipped without
../shared).
"""

from __future__ import annotations

import numpy as np
import pytest

from backends.kane_native.compiled_outputs import STRUCT_NAMES
from backends.kane_native.fast import FastKane
from backends.kane_native.outputs import structural_outputs
from backends.kane_native.simulate import build, simulate
from harness.errors import CaseError
from harness.paths import SHARED_DIR
from harness.spec import default_spec
from harness.spec.cases import Case, get_case, read_case

#: Relative agreement (of each channel's largest |value|) of the compiled and the numpy path over a short run
REL_TOL = 1e-10
SHARED_CASES = SHARED_DIR / "reference" / "openfast"
#: One xdist worker runs this module, with the short loss-of-dynamics study (tests/studies/test_reduced_gate.py): on
#: an empty numba cache the first test compiles kane_native's fused loop and the first per-step test that path's
#: kernels (abm4_step, level_udot, node_motion, structural_channels: about 13 CPU-s); two workers starting them at
#: once would compile the per-step kernels twice, or wait idle for the fused loop's lock.
pytestmark = pytest.mark.xdist_group("kane_native_compiling")


def _worst(case: Case) -> tuple[float, str]:
    """The largest relative difference over all channels of the two kernels and its channel."""
    spec = default_spec()
    fast = simulate(spec, case, kernel="compiled")
    ref = simulate(spec, case, kernel="python")
    assert list(fast.channels) == list(ref.channels)
    assert np.array_equal(fast.time, ref.time)
    worst = (0.0, "")
    for name, values in ref.channels.items():
        scale = float(np.max(np.abs(values)))
        diff = float(np.max(np.abs(fast.channels[name] - values)))
        rel = diff / scale if scale > 0.0 else diff
        worst = max(worst, (rel, name))
    return worst


def _shared_case(name: str) -> Case:
    path = SHARED_CASES / name / "case.json"
    if not path.is_file():
        pytest.skip(f"shared reference case not found at {path}")
    return read_case(path)


@pytest.mark.parametrize(("name", "tmax"), [("rated_steady", 2.0), ("free_decay_parked", 2.0)])
def test_compiled_equals_python_builtin(name: str, tmax: float) -> None:
    rel, channel = _worst(get_case(name).with_sim(tmax=tmax))
    assert rel < REL_TOL, f"{name}: {channel} differs by {rel:.2e} of its largest value"


def test_compiled_equals_python_rosco() -> None:
    from harness.physics.controller.errors import ControllerLoadError
    from harness.physics.controller.rosco import find_rosco

    case = _shared_case("rosco_16ms")
    try:
        find_rosco()
    except ControllerLoadError as exc:
        pytest.skip(f"ROSCO not available: {exc}")
    rel, channel = _worst(case.with_sim(tmax=2.0))
    assert rel < REL_TOL, f"rosco_16ms: {channel} differs by {rel:.2e} of its largest value"


def test_compiled_equals_python_turbulent() -> None:
    rel, channel = _worst(_shared_case("turb_8ms_vs").with_sim(tmax=2.0))
    assert rel < REL_TOL, f"turb_8ms_vs: {channel} differs by {rel:.2e} of its largest value"


def test_per_step_path_equals_the_fused_loop(monkeypatch: pytest.MonkeyPatch) -> None:
    """rated_steady runs on the fully compiled loop; the per-step loop (Python between the kernels, as for a DLL or
    a TurbSim field) gives the same channels to 1e-10 over 1 s."""
    import backends.kane_native.compiled as compiled

    spec, case = default_spec(), get_case("rated_steady").with_sim(tmax=1.0)
    fused = simulate(spec, case)
    monkeypatch.setattr(compiled.compiled_step_loop, "__defaults__", (False,))
    per_step = simulate(spec, case)
    for name, values in fused.channels.items():
        scale = max(float(np.max(np.abs(values))), 1e-300)
        assert float(np.max(np.abs(per_step[name] - values))) / scale < REL_TOL, name


def _loop_channels(case: Case, fused: bool) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The compiled step loop's output on the fused loop or the per-step loop (a fresh ServoDyn for each)."""
    from backends.kane_native.compiled import compiled_step_loop
    from backends.kane_native.coupled import AeroElasticLoads
    from backends.kane_native.simulate import CoupledModules
    from harness.physics.controller.from_case import servodyn_session

    spec = default_spec()
    setup = build(spec, case)
    aero = AeroElasticLoads(setup.model, spec, case) if case.aero_enabled else None
    with servodyn_session(spec, case) as servo:
        return compiled_step_loop(CoupledModules(setup.model, aero, servo), setup.x0, case, None, fused=fused)


@pytest.mark.parametrize("name", ["rosco_16ms", "turb_16ms_rosco", "turb_8ms_vs"])
def test_fused_loop_equals_the_per_step_loop_bit_for_bit(name: str) -> None:
    """A controller DLL (ServoDyn between one-step chunks, its measured inputs from the kernel as a vector) and a
    TurbSim field (evaluated in the kernel) on the fused loop give exactly the per-step loop's channels over
    0.5 s (the same kernels in the same order; ServoDyn's inputs extrapolated and sent to the DLL alike)."""
    case = _shared_case(name)
    if case.control.uses_dll:
        from harness.physics.controller.errors import ControllerLoadError
        from harness.physics.controller.rosco import find_rosco

        try:
            find_rosco()
        except ControllerLoadError as exc:
            pytest.skip(f"ROSCO not available: {exc}")
    case = case.with_sim(tmax=0.5)
    t_fused, fused = _loop_channels(case, True)
    t_step, per_step = _loop_channels(case, False)
    assert np.array_equal(t_fused, t_step)
    assert list(fused) == list(per_step)
    differ = [nm for nm, values in per_step.items() if not np.array_equal(fused[nm], values)]
    assert not differ, f"{name}: {len(differ)} channels differ, e.g. {differ[:3]}"


def test_compiled_outputs_have_the_python_order_and_values() -> None:
    """The compiled ElastoDyn channels are the numpy function's, in its order, to 1e-12 of each channel's
    magnitude (plus 1e-9 absolute, kN/m), at a deflected, moving state with blade loads."""
    from backends.kane_native.compiled_outputs import output_constants, structural_channels
    from backends.kane_native.model import Loads

    spec, case = default_spec(), get_case("rated_steady")
    model = build(spec, case).model
    rng = np.random.default_rng(3)
    q, u = rng.normal(scale=0.05, size=16), rng.normal(scale=0.1, size=16)
    model.pitch = np.array([0.05, 0.06, 0.07])
    bf, bm = rng.normal(scale=3e3, size=(3, model.n_bn, 3)), rng.normal(scale=1e3, size=(3, model.n_bn, 3))
    fast = FastKane(model)
    loads = Loads(blade_force=bf, blade_moment=bm, gen_torque=4e4, yaw_moment=1e5)
    udot, kin = fast.accelerations(q, u, loads)
    ref = structural_outputs(model, kin, udot, loads)
    assert tuple(ref) == STRUCT_NAMES
    out = np.empty(len(STRUCT_NAMES))
    structural_channels(q, u, udot, model.pitch.copy(), bf, bm, True, fast._sc, fast._bl, fast._tw,
                        *output_constants(model), out)
    expected = np.array(list(ref.values()))
    assert np.allclose(out, expected, rtol=1e-12, atol=1e-9)


def test_unknown_kernel_is_a_case_error() -> None:
    with pytest.raises(CaseError, match="kernel must be"):
        simulate(default_spec(), get_case("rated_steady").with_sim(tmax=0.01), kernel="fortran")
