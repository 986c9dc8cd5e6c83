"""Where kanewt's own files are: the source checkout and the package data of ``reference``.

Every module that needs a path inside the checkout (the built-in cases, the embedded turbine, the
tolerance and golden files, ``benchmarks/``, ``reports/``) takes it from here, so the layout is stated once.
"""

from __future__ import annotations

from pathlib import Path

#: Root of the kanewt source tree (the folder holding ``harness/``, ``backends/`` and ``reference/``).
REPO_ROOT = Path(__file__).resolve().parents[1]

#: The package data: embedded turbine, built-in cases, compact OpenFAST references, tolerances, goldens.
REFERENCE_DIR = REPO_ROOT / "reference"

#: Default folder of generated reports (not versioned).
REPORTS_DIR = REPO_ROOT / "reports"

#: The read-only shared material of the project, when it sits beside the checkout (``../shared``).
SHARED_DIR = (REPO_ROOT.parent / "shared").resolve()
