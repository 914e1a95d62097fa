"""tactile: robotic whisker sensing.

Simulates a slender elastic whisker in contact with round obstacles (large-deflection
elastica, finite obstacle radius, Coulomb friction with stick and slip) and computes the
loads a whisker sensor measures at its base.

The mechanics live in :mod:`tactile.mechanics` (numpy and scipy only). Everything is
nondimensional inside (``EI = 1``, ``L = 1``); :mod:`tactile.units` converts at the edge.
"""

__version__ = "0.1.0"
