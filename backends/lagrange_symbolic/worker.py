"""The fresh process of one derivation measurement: ``python -m backends.lagrange_symbolic.worker JOB``.

``JOB`` is a :class:`harness.run.capabilities.MeasureJob` as JSON (without ``started``); the measurement
itself is :func:`backends.lagrange_symbolic.measure.measure`. The derivation-cost study
(:mod:`harness.studies.derivation_cost`) starts this process through the backend's ``derivation``
capability and enforces the wall budget.
"""

import time

STARTED = time.perf_counter()  # before any import: the measured import time starts here

import json  # noqa: E402
import sys  # noqa: E402

if __name__ == "__main__":
    from backends.lagrange_symbolic.measure import measure
    from harness.run.capabilities import MeasureJob

    measure(MeasureJob(**json.loads(sys.argv[1]), started=STARTED))
