"""The networks and pure-torch pieces of the learner: the height estimator and its loss (``estimator``), the
deployable inference graph (``policy``), the left/right mirror of observations and actions (``symmetry``)."""
