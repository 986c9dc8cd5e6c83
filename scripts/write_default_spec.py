"""Write the embedded default turbine (reference/nrel5mw/) from the public NREL 5MW OpenFAST deck.

    python scripts/write_default_spec.py [../shared/nrel5mw/NREL5MW_Land.fst]

The numbers carry over from the deck; the files are kanewt's own format (harness.spec.files).
tests/spec/test_spec_default.py checks that the result equals what the deck reader gives, field by field.
"""

from __future__ import annotations

import sys
from pathlib import Path

from harness.deck.reader import read_deck
from harness.paths import REFERENCE_DIR, SHARED_DIR
from harness.spec.files import write_spec
from harness.spec.validate import validate


def main(argv: list[str]) -> int:
    fst = Path(argv[1]) if len(argv) > 1 else SHARED_DIR / "nrel5mw" / "NREL5MW_Land.fst"
    spec = validate(read_deck(fst).spec, str(fst))
    spec.name = "NREL 5MW land-based"
    out = write_spec(spec, REFERENCE_DIR / "nrel5mw",
                     header="NREL 5MW land-based reference turbine (Jonkman et al. 2009), numbers from the "
                            "public OpenFAST deck.")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv))
