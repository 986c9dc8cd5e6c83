"""The precomputed load map equals the reference transfer (OpenFAST Line2-to-Point) and conserves loads."""

from __future__ import annotations

import numpy as np

from harness.physics.mapping import LineToPointMap, lump_line_loads
from harness.physics.structure import turbine_parameters
from harness.spec import default_spec


def test_load_map_conserves_force_and_moment() -> None:
    spec = default_spec()
    bp = turbine_parameters(spec).blade
    span = np.asarray(spec.aero_blade.BlSpn)
    lmap = LineToPointMap(span, bp.r_nodes, np.full(bp.r_nodes.size, bp.dr))
    rng = np.random.default_rng(3)
    axis = np.array([0.1, -0.2, 1.0]) / np.linalg.norm([0.1, -0.2, 1.0])
    p_aero = span[:, None] * axis + rng.normal(0, 0.05, (span.size, 3))
    p_struct = bp.r_nodes[:, None] * axis + rng.normal(0, 0.05, (bp.r_nodes.size, 3))
    f = rng.normal(0, 1000, (span.size, 3))
    m = rng.normal(0, 100, (span.size, 3))
    fs, ms = lmap(p_aero, f, m, p_struct)
    f_lump, m_lump = lump_line_loads(p_aero, f, m, lengths=np.diff(span))  # the same integral, unaugmented
    total_f = f_lump.sum(0)
    total_m = (np.cross(p_aero, f_lump) + m_lump).sum(0)
    assert np.allclose((fs * bp.dr).sum(0), total_f, rtol=1e-12, atol=1e-9)
    assert np.allclose((np.cross(p_struct, fs) + ms).sum(0) * bp.dr, total_m, rtol=1e-12, atol=1e-7)
    # OpenFAST's augmented mesh: lumping on the union of aero and structural spans, then nearest node
    aug = lmap.span_aug
    inside = bp.r_nodes[(bp.r_nodes > span[0]) & (bp.r_nodes < span[-1])]
    assert np.all(np.min(np.abs(inside[:, None] - aug[None]), axis=1) <= 1e-12 * span[-1])
    new = inside[np.min(np.abs(inside[:, None] - span[None]), axis=1) > 1e-9]  # 30.75 m is an AeroDyn node
    assert aug.size == span.size + new.size and np.all(np.diff(aug) > 0)
    p_aug = lmap.interp @ p_aero
    f_aug_pt, _ = lump_line_loads(p_aug, lmap.interp @ f, lmap.interp @ m, lengths=np.diff(aug))
    near = np.argmin(np.abs(aug[:, None] - bp.r_nodes[None]), axis=1)
    expect = np.zeros_like(fs)
    np.add.at(expect, near, f_aug_pt)
    assert np.allclose(fs * bp.dr, expect, rtol=1e-12, atol=1e-9)
