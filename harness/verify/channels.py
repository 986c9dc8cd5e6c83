"""The output channels kanewt's verification is about.

``PAPER_CHANNELS`` are the comparison channels of the paper's Figs 6-11 (OpenFAST names): blade-1 tip
deflection out of and in the rotor plane (``OoPDefl1``, ``IPDefl1``, m), tower-top fore-aft and
side-to-side displacement (``TTDspFA``, ``TTDspSS``, m), nacelle yaw (``NacYaw``, deg) and low-speed-shaft
speed (``LSSTipVxa``, rpm); ElastoDyn.f90 ``ED_CalcOutput`` defines them. The report's list is the
``[paper]`` table of ``reference/tolerances.toml``.
"""

from __future__ import annotations

PAPER_CHANNELS: tuple[str, ...] = ("OoPDefl1", "IPDefl1", "TTDspFA", "TTDspSS", "NacYaw", "LSSTipVxa")
