"""Backend options (harness/run/registry.py ``Option``, ``SimOptions.checked``): defaults, conversion and the
errors every backend gives for unknown options and bad values."""

from __future__ import annotations

import pytest

from harness.errors import CaseError
from harness.run.registry import Option, SimOptions

ALLOWED = {"scheme": Option("loose", choices=("loose", "monolithic", "tight")), "ablate": Option(False),
           "elements": Option(24, low=2, high=200), "rho": Option(0.9, low=0.0, high=1.0)}


def test_defaults_and_converted_values() -> None:
    assert SimOptions().checked("b", ALLOWED) == {"scheme": "loose", "ablate": False, "elements": 24, "rho": 0.9}
    got = SimOptions(extra={"scheme": "tight", "ablate": "TRUE", "elements": "8", "rho": "0.5"}).checked("b", ALLOWED)
    assert got == {"scheme": "tight", "ablate": True, "elements": 8, "rho": 0.5}
    assert isinstance(got["elements"], int) and isinstance(got["rho"], float)
    for text, value in (("yes", True), ("1", True), ("No", False), ("0", False), (False, False)):
        assert SimOptions(extra={"ablate": text}).checked("b", ALLOWED)["ablate"] is value


def test_unknown_option_names_the_backend_and_the_known_ones() -> None:
    with pytest.raises(CaseError, match=r"^b: unknown option\(s\) pitch, zeta; known: scheme, ablate, elements, rho$"):
        SimOptions(extra={"zeta": "1", "pitch": "2"}).checked("b", ALLOWED)


@pytest.mark.parametrize(("name", "value", "allowed"), [
    ("scheme", "rigid", "'loose', 'monolithic' or 'tight'"),
    ("ablate", "maybe", "true or false"),
    ("elements", "1", r"an integer in \[2, 200\]"),
    ("elements", "8.5", r"an integer in \[2, 200\]"),
    ("rho", "nan", r"a number in \[0, 1\]"),
    ("rho", "1.5", r"a number in \[0, 1\]"),
    ("rho", True, r"a number in \[0, 1\]"),
])
def test_bad_value_says_what_is_allowed(name: str, value: object, allowed: str) -> None:
    with pytest.raises(CaseError, match=rf"^b: option {name} must be {allowed}, found {value!r}$"):
        SimOptions(extra={name: value}).checked("b", ALLOWED)


def test_every_backend_checks_its_options_with_the_shared_helper() -> None:
    from harness.run.registry import get_backend
    from harness.spec import default_spec
    from harness.spec.cases import get_case

    case = get_case("free_decay_parked").with_sim(tmax=0.01)
    for backend, bad in (("kane_native", {"axial_shortening": "perhaps"}), ("kane_native", {"coupling": "tight"}),
                         ("exudyn", {"spectral_radius": "2"}), ("reduced", {"tower_rotation": "2"}),
                         ("kane_symbolic", {"integrator": "euler"}), ("lagrange_symbolic", {"cache": "maybe"})):
        name = next(iter(bad))
        with pytest.raises(CaseError, match=rf"^{backend}: option {name} must be .*, found "):
            get_backend(backend).simulate(default_spec(), case, SimOptions(extra=bad))
