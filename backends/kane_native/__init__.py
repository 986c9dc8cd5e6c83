"""kane_native: the 16-DOF ElastoDyn-class flexible multibody model by numeric Kane's method."""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from harness.run.registry import Backend


def backends() -> list[Backend]:
    from backends.kane_native.campbell import campbell_for_case
    from backends.kane_native.run import linear_model_for_case, modes_for_case, run_case
    from harness.results import kanewt_version
    from harness.run.registry import Backend

    return [Backend(
        name="kane_native",
        description="16-DOF ElastoDyn-class flexible model of the turbine by numeric Kane's method (ABM4)",
        simulate=run_case, version=kanewt_version, modes=modes_for_case,
        campbell=campbell_for_case, linear_model=linear_model_for_case)]
