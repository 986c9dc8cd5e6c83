"""The derivation-cost study (paper conclusion 2): Euler-Lagrange vs Kane over the DOF hierarchy, measured.

The backend that derives its equations symbolically offers a ``derivation`` capability
(:class:`harness.run.capabilities.Derivation`: its methods, the Lagrange/Kane pairs per library, the
named DOF sets, a worker module and the labour count); this study reaches it through the registry only.

* :mod:`.measure`: one derivation in a fresh process with a wall budget (the backend's worker);
* :mod:`.hierarchy`: every DOF set with every method, repeated, aggregated into the cost table; a
  method that runs out of budget on a set is not run on the sets that contain it (``status =
  "skipped"``; its cost is censored at the budget, like the timeout itself);
* :mod:`.analysis`: Lagrange/Kane ratios (with censored lower bounds) and log-log slopes;
* :mod:`.statement`: which parts of the paper's claim ("Kane's method reduces the labour of deriving the
  equations of motion, the more so the more coupled the model") the numbers support, comparing
  Lagrange with Kane within each library, and the markdown table;
* :mod:`.figure`: each cost against the number of DOFs on log-log axes, timeouts as censored markers;
* :mod:`.cli`: ``kanewt study derive`` (alias ``kanewt derive``).

The measured table shown in the reports is ``reference/derivation/derivation_cost.json``.
"""
