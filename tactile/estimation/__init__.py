"""Obstacle estimation from a whisker's base signals.

Frames in (:mod:`tactile.estimation.signals`), obstacles out: the estimator protocol
(:mod:`tactile.estimation.protocol`), the built-in methods (:mod:`tactile.estimation.methods`:
``ukf``, ``lookup``, ``inverse``, ``classic``), the lookup table and measurement models
(:mod:`tactile.estimation.lookup`, :mod:`tactile.estimation.model`), least squares
(:mod:`tactile.estimation.fit`), the filterpy adapter (:mod:`tactile.estimation.ukf`),
tracks, the classic estimation baselines (:mod:`tactile.estimation.baselines`), the
Cramér-Rao bound, scoring estimates against the truth (:mod:`tactile.estimation.scoring`)
and the command. SI at the edges, nondimensional inside (the table and the filter's
state). The benchmark that runs estimators on a suite is :mod:`tactile.bench.estimator`.
"""
