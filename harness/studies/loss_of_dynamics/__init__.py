"""The loss-of-dynamics study (paper section 4, Fig 12): the reduced literature model against kane_native
and OpenFAST.

The reduced model (backend ``reduced``: tower FA1/SS1, one flap mode per blade, constant rotor speed, no
tower-top rotation) and the full 16-DOF model (``kane_native``) run ``rated_steady``; the study measures how
the reduced model's tower side-to-side motion (``TTDspSS``) differs in mean and damping, and locates the
difference with ablations of the full model and the linearized side-to-side modes (the backends'
``linear_model`` capability). Backends are reached through the registry only.

* :mod:`.runs`: the runs and the two variants (full, short);
* :mod:`.metrics`: side-to-side metrics, channel errors, the paper's claim;
* :mod:`.modes`: side-to-side modes without aerodynamics;
* :mod:`.study`: running, storing and analysing (the report schema);
* :mod:`.findings`: the findings in words; :mod:`.golden`: the stored numbers of the gates;
* :mod:`.cli`: ``kanewt study loss``.
"""
