"""Published reference values the oracle tests check against."""

#: Bisshopp & Drucker (1945), cantilever with a dead tip load perpendicular to its axis:
#: alpha = P L^2 / EI -> (tip slope in degrees, x_tip / L, y_tip / L).
BISSHOPP_DRUCKER = [
    (0.5, 14.0107, 0.98408, 0.16214),
    (1.0, 26.4335, 0.94357, 0.30172),
    (2.0, 44.7910, 0.83936, 0.49346),
    (5.0, 69.6355, 0.61237, 0.71379),
    (10.0, 81.9493, 0.44500, 0.81061),
]
