"""The loss-of-dynamics study's findings in words, generated from the report's numbers (no fixed conclusions)."""

from __future__ import annotations

from typing import Any


def findings(report: dict[str, Any]) -> list[str]:
    """Plain-language statements from the numbers of ``report`` (:mod:`.study` for the schema)."""
    m, c = report["models"], report["claim"]
    full, red = m["full"]["ttdspss"], m["reduced"]["ttdspss"]
    out = [f"TTDspSS mean over {report['window_s'][0]:g}-{report['window_s'][1]:g} s: full {full['mean_m']:.4f} m, "
           f"OpenFAST {m['openfast']['ttdspss']['mean_m']:.4f} m, reduced {red['mean_m']:.2e} m "
           f"(relative difference {c['mean_rel_diff']:.0%})."]
    if not red["excited"]:
        out.append("In the reduced model nothing excites the side-to-side mode in this case: the decaying "
                   "side-to-side oscillation of the full model is absent.")
    if c["damping_factor"] is not None:
        out.append(f"Side-to-side damping ratio: full {c['zeta_full']:.4f}, reduced ({c['damping_basis']}) "
                   f"{c['zeta_reduced']:.4f}: factor {c['damping_factor']:.2f}.")
    if "reduced_tower_rotation" in m:
        rot = m["reduced_tower_rotation"]["ttdspss"]
        out.append(f"Restoring only the tower-top rotation in the reduced model gives a mean of {rot['mean_m']:.4f} m"
                   + (f" and a damping ratio of {rot['damping']['zeta_fit']:.4f}" if rot["damping"] else "") + ".")
    est = report["mechanism"]["static_estimate"]
    out.append(f"Static estimate from the rotor torque through the tower-top slope: {est['ttdspss_m']:.4f} m "
               f"(full model mean {est['ttdspss_full_mean_m']:.4f} m).")
    out += _modes_finding(report["mechanism"]["modes"])
    for a in report["ablations"]:
        if a["delta"]["zeta_rel"] is not None and abs(a["delta"]["zeta_rel"]) > 0.2:
            out.append(f"Ablation '{a['label']}' changes the side-to-side damping ratio by "
                       f"{a['delta']['zeta_rel']:+.0%}.")
    out.append("The paper's claim " + ("holds" if c["holds"] else "does not hold") + f" (mean: "
               f"{'yes' if c['mean_holds'] else 'no'}, damping: {'yes' if c['damping_holds'] else 'no'}).")
    return out


def _modes_finding(md: dict[str, Any]) -> list[str]:
    """The linearized side-to-side damping ratios with and without the generator torque law."""
    if not (md["full_structural"] and md["full_generator"] and md["full_generator_region3"]):
        return []
    gen, reg3 = md["full_generator"], md["full_generator_region3"]
    return [f"Linearized kane_native side-to-side mode without aerodynamics: damping ratio "
            f"{md['full_structural']['damping_ratio']:.4f} (structure only), "
            f"{gen['damping_ratio']:.4f} with the generator torque law at {gen['rotor_rpm']:.2f} rpm "
            f"(torque slope {gen['gen_torque_slope_Nms']:.0f} N m s/rad on the HSS), "
            f"{reg3['damping_ratio']:.4f} at {reg3['rotor_rpm']:.2f} rpm "
            f"(slope {reg3['gen_torque_slope_Nms']:.0f}); reduced model "
            f"{md['reduced_structural']['damping_ratio']:.4f}."]
