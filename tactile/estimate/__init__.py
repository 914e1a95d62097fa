"""Obstacle estimation from a whisker's base signals.

Frames in (:mod:`tactile.estimate.signals`), obstacles out: the estimator protocol
(:mod:`tactile.estimate.protocol`), the built-in methods (:mod:`tactile.estimate.methods`:
``ukf``, ``lookup``, ``inverse``, ``classic``), the lookup table and measurement models
(:mod:`tactile.estimate.lookup`, :mod:`tactile.estimate.model`), least squares
(:mod:`tactile.estimate.fit`), the filterpy adapter (:mod:`tactile.estimate.ukf`),
tracks, the classic estimation baselines (:mod:`tactile.estimate.baselines`), the
Cramér-Rao bound, scoring estimates against the truth (:mod:`tactile.estimate.scoring`)
and the command. SI at the edges, nondimensional inside (the table and the filter's
state). The benchmark that runs estimators on a suite is :mod:`tactile.bench.estimator`.
"""
