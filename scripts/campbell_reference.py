"""Regenerate reference/campbell/openfast_<rpm>rpm.json: OpenFAST v5's Campbell points through the openfast backend.

Each file holds one rotor speed of the NREL 5MW Campbell diagram (case ``free_decay_parked`` made structural by
``harness.run.campbell.campbell_case``: aero off, GenDOF off, zero initial deflections), computed by OpenFAST's
``CalcSteady`` linearization at 36 azimuths (``backends.openfast.campbell.linearize``), MBC3 and azimuth
averaging, with the OpenFAST version and commit, the deck settings, the spec hash and the date. The ``.lin``
files are not kept.

    KANEWT_OPENFAST=/work/openfast/install/bin/openfast python scripts/campbell_reference.py 0 3 6 9 12.1

Each spinning point takes about 2.5 min of CPU (550-600 s simulated until CalcSteady converges).
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import sys
from pathlib import Path

from backends.openfast.campbell import linearize
from harness.run.campbell import campbell_case, modes_to_json
from harness.spec import default_spec, spec_hash
from harness.spec.cases import get_case
from harness.verify.campbell import REFERENCE_DIR, REFERENCE_SCHEMA, reference_path

BASE_CASE = "free_decay_parked"


def compact_json(doc: dict) -> str:
    """``doc`` with one top-level entry, and one mode, per line."""
    head = [f" {json.dumps(k)}: {json.dumps(v)}" for k, v in doc.items() if k != "modes"]
    modes = ",\n".join("  " + json.dumps(m) for m in doc["modes"])
    return "{\n" + ",\n".join(head) + ',\n "modes": [\n' + modes + "\n ]\n}\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("rpms", nargs="+", type=float, help="rotor speeds (rpm)")
    ap.add_argument("--azimuths", type=int, default=36)
    ap.add_argument("--out", type=Path, default=REFERENCE_DIR)
    ap.add_argument("--exe", default=None, help="OpenFAST executable (default: KANEWT_OPENFAST or PATH)")
    args = ap.parse_args(argv)
    spec = default_spec()
    case = get_case(BASE_CASE)
    for rpm in args.rpms:
        lin = linearize(spec, case, rpm, args.azimuths, options={"exe": args.exe} if args.exe else None)
        meta = lin.metadata
        doc = {
            "schema": REFERENCE_SCHEMA, "rotor_speed_rpm": rpm, "n_azimuth": len(lin.series.files),
            "base_case": BASE_CASE, "case_settings": campbell_case(case, rpm).to_dict(),
            "spec_name": spec.name, "spec_hash": spec_hash(spec),
            "openfast_version": meta["openfast_version"], "openfast_commit": meta["openfast_commit"],
            "openfast_header": meta["openfast_header"], "openfast_precision": meta["openfast_precision"],
            "deck_settings": meta["deck_settings"],
            "lin_times_s": [min(meta["lin_times_s"]), max(meta["lin_times_s"])],
            "mbc3": "Bir's MBC3 of each .lin file (header azimuth and rotor speed), plain mean over the azimuths",
            "created": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
            "generator": "scripts/campbell_reference.py",
            "modes": modes_to_json(lin.modes),
        }
        path = reference_path(rpm, args.out)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(compact_json(doc))
        print(f"{rpm:g} rpm: {len(lin.modes)} modes, linearized at t = {doc['lin_times_s'][0]:.3f} .. "
              f"{doc['lin_times_s'][1]:.3f} s in {meta['wall_time_s']:.0f} s wall; wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
