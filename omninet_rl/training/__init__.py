"""Training a policy: a run's ranks, env, seeds and folder (``launch``), what happens before its first PPO iteration
(``start``: the demonstration warm start from the scripted hops of ``demos``, or an exported policy), and running a
recipe stage by stage (``recipe``)."""
