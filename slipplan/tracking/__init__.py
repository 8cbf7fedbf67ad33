"""Closed-loop tracking of a plan (the paper's named next step, Sect. 6).

A plan (:mod:`slipplan.planning`) is an open-loop reference.  Here a sampled controller drives it
on a **true** model that may differ from the **nominal** model the plan was made on:

- :mod:`~slipplan.tracking.reference`: the plan brought to the sample grid (the held torques, the
  nominal trajectory at the samples and its linearisation A_k, B_k);
- :mod:`~slipplan.tracking.truth`: the true model, the nominal one with its mismatch applied (also
  the parameter errors of the open-loop robustness study, :mod:`slipplan.analysis.robustness`);
- :mod:`~slipplan.tracking.controllers`: the controllers and their registry, one interface;
- :mod:`~slipplan.tracking.loop`: the closed loop (zero-order hold, noise, delay).
"""
