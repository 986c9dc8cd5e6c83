"""Errors raised by the aerodynamics package for bad user input.

Every message names the blade and node (1-based, as in AeroDyn's ``B1N3`` channels) and,
where known, the span of the node, so that a bad deck entry can be found quickly.
"""

from __future__ import annotations

from harness.errors import KanewtError

__all__ = ["AeroInputError", "node_label"]


class AeroInputError(KanewtError, ValueError):
    """Input to the BEM / rotor aerodynamics is invalid (negative chord, NaN velocity, ...)."""


def node_label(blade: int | None, node: int | None, span: float | None = None) -> str:
    """Return ``"blade K, node J, span R m"`` for 0-based ``blade``/``node`` indices.

    Parts that are ``None`` are left out; indices are printed 1-based.
    """
    parts: list[str] = []
    if blade is not None:
        parts.append(f"blade {blade + 1}")
    if node is not None:
        parts.append(f"node {node + 1}")
    if span is not None:
        parts.append(f"span {span:.4g} m")
    return ", ".join(parts)
