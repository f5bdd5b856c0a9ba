"""The paper's experiments (Sec. III), as functions returning data, and their plots.

* :mod:`.common`: the shared simulation loop (:func:`common.run` -> :class:`common.Trace`),
  settling, hung loads, rocking and fall metrics (gains: :mod:`propgc_env.gains`).
* :mod:`.table1`: Table I, sensor errors on the right knee's estimate in a static stance.
* :mod:`.knee_load`: Fig. 3, knees compliant, a load at t = 4 s, proportional vs direct in the loop.
* :mod:`.hip_load`: Fig. 4, hips compliant (K = 100, D = 5), the paper's loading schedule.
* :mod:`.startup`: Sec. III-C, lowering the robot onto its feet with and without the mass ramp.
* :mod:`.push`: a lateral-push diagnostic of the closed loop (not in the paper).
* :mod:`.plots` (matplotlib, Agg) and :mod:`.report` (markdown, JSON, CSV) turn results into files.

``propgc reproduce ...`` (:mod:`propgc_env.cli`) runs them; docs/reproduction.md shows the results.
"""
