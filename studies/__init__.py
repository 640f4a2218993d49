"""pushpose.studies: the studies built on the contracts in :mod:`pushpose`.

Each module is one study or command: ``runner`` (``pushpose run``), ``regress`` (the
agreement gate), ``compare`` (agreement metrics), ``experiment`` (engines as the paper's
experiment), ``convergence`` (error against support points and time step),
``assumptions`` (the cost of the paper's assumptions) and ``table1`` (the paper's Table 1).
They use the contracts (scenario, geometry, trajectory, simulator, registry, jobs); nothing
in the contracts imports a study.
"""
