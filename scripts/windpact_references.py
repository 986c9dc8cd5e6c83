"""Regenerate the WindPACT 1.5 MW package data: ``reference/windpact/`` (turbine, case references).

Reads the WindPACT deck of ``../shared/reference/openfast/windpact_9ms/deck/WP.fst`` (or ``--deck``), writes
the turbine in kanewt's own format to ``reference/windpact/turbine/`` (``kanewt spec write``: the numbers of
the deck, none of its files) and checks that it reads back to the same spec, then runs OpenFAST (the
``openfast`` backend, which writes the deck for the spec and case) on each case file of
``reference/windpact/cases/`` that is not the deck's own case (that one's reference is the shared run), and
stores each run as a reference in ``reference/windpact/<case>/<spec hash>/``
(:func:`harness.results.library.store_reference`; OpenFAST's provenance in ``reference.json``), keeping only
the channels the tolerance file and tests use, so that the package data stays compact.

Usage (from the repository root; needs an OpenFAST v5 executable: ``--exe``, ``$KANEWT_OPENFAST`` or PATH)::

    python scripts/windpact_references.py [--deck FILE.fst] [--exe PATH] [CASE ...]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from harness.paths import SHARED_DIR  # noqa: E402
from harness.results import Result  # noqa: E402
from harness.results.library import OPENFAST_PROVENANCE, store_reference  # noqa: E402
from harness.run.inputs import load_spec  # noqa: E402
from harness.run.runner import run_backend  # noqa: E402
from harness.spec import spec_hash  # noqa: E402
from harness.spec.cases import get_case  # noqa: E402
from harness.spec.files import read_spec, write_spec  # noqa: E402
from harness.spec.model import compare_specs  # noqa: E402

OUT = REPO / "reference" / "windpact"
DECK = SHARED_DIR / "reference" / "openfast" / "windpact_9ms" / "deck" / "WP.fst"
#: The deck's own case: its reference is the shared run (windpact_9ms.out.gz beside the deck).
OWN_CASE = "windpact_9ms"
#: Channels kept in the stored references (the paper channels, the DOFs, the rotor and generator, the
#: blade-root bending and pitching moments, the rotor aerodynamics and three AeroDyn node quantities of the
#: case's output nodes); with the cases' 0.02 s output step a 60 s reference is 0.4-0.7 MB.
KEEP = ("Azimuth", "RotSpeed", "GenSpeed", "NacYaw", "OoPDefl1", "IPDefl1", "TTDspFA", "TTDspSS", "LSSTipVxa",
        "RootMyc1", "RootMzc1", "RtAeroCp", "RtAeroCt", "GenPwr", "GenTq")
NODE_QUANTITIES = ("Alpha", "Fx", "Fy")


def kept_channels(result: Result, n_nodes: int) -> list[str]:
    """The channels of ``result`` to store: :data:`KEEP`, every ``Q_*`` and the node channels."""
    nodes = [f"B1N{m}{q}" for m in range(1, n_nodes + 1) for q in NODE_QUANTITIES]
    return [n for n in result.names if n in KEEP or n.startswith("Q_") or n in nodes]


def write_turbine(deck: Path) -> Path:
    """``reference/windpact/turbine/`` from ``deck``, read back and compared field by field."""
    spec = load_spec(deck=deck)
    folder = write_spec(spec, OUT / "turbine",
                        header=f"Written by scripts/windpact_references.py from {deck.name} (the r-test WindPACT "
                               "deck of ../shared/reference/openfast/windpact_9ms).").parent
    diffs = compare_specs(spec, read_spec(folder))
    if diffs:
        raise SystemExit(f"{folder}: the written spec does not read back equal: {diffs[:3]}")
    return folder


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("cases", nargs="*", help="case names (default: every case file but the deck's own)")
    ap.add_argument("--deck", type=Path, default=DECK, help="the WindPACT deck (default: %(default)s)")
    ap.add_argument("--exe", default=None, help="OpenFAST executable (default: $KANEWT_OPENFAST or PATH)")
    args = ap.parse_args(argv)
    if not args.deck.is_file():
        ap.error(f"deck not found: {args.deck}")
    turbine = write_turbine(args.deck)
    spec = read_spec(turbine)
    print(f"turbine {spec.name[:40]}... ({spec_hash(spec)}) in {turbine}")
    names = args.cases or sorted(p.stem for p in (OUT / "cases").glob("*.toml") if p.stem != OWN_CASE)
    extra = {"exe": args.exe} if args.exe else {}
    for name in names:
        case = get_case(str(OUT / "cases" / f"{name}.toml"))
        result = run_backend("openfast", spec, case, quiet=True, extra=extra)
        meta = result.metadata
        keep = result.select(kept_channels(result, len(case.outputs.blade_nodes)))
        provenance = {k: meta[k] for k in OPENFAST_PROVENANCE if k in meta}
        provenance.update(made_by="scripts/windpact_references.py", spec_source="reference/windpact/turbine",
                          case_source=f"reference/windpact/cases/{name}.toml", channels_kept=len(keep.names))
        where = store_reference(keep, case.to_dict(), spec.name, spec_hash(spec), OUT, provenance)
        size = sum(p.stat().st_size for p in where.iterdir()) / 1e6
        print(f"{name}: OpenFAST {meta.get('openfast_version')} {case.sim.tmax:g} s in "
              f"{meta.get('wall_time_s', 0.0):.1f} s wall; {len(keep.names)} channels, {size:.2f} MB in {where}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
