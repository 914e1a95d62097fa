"""The Cramér-Rao lower bound of an obstacle's ``(x, y, R[, mu])`` from a sweep.

For Gaussian noise of covariance ``Sigma = diag(sigma^2)`` per frame and a measurement
model ``h(theta)``, the Fisher information of the frames is ``J^T Sigma^{-1} J`` with
``J = dh/dtheta`` stacked over the frames; any unbiased estimator's covariance is at
least its inverse (Kay, *Fundamentals of Statistical Signal Processing I*, ch. 3). ``J``
is taken by central differences of the lookup model, polished to the solver's
tolerance (:class:`tactile.estimation.model.LookupModel`; the exact model for path
episodes), in the onset coordinates of :mod:`tactile.estimation.fit`, and the bound is
mapped to SI through their Jacobian (the bound transforms exactly so under a
reparametrisation).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from tactile.estimation.fit import Observation, Residuals, anchor_for
from tactile.estimation.model import LookupModel
from tactile.estimation.signals import Noise

__all__ = ["crlb", "centre_rms_bound"]

Array = NDArray[np.float64]


def crlb(
    observations: list[Observation],
    centre: tuple[float, float],
    radius: float,
    mu: float,
    noise: Noise,
    *,
    fit_mu: bool = False,
    model: LookupModel | None = None,
) -> Array:
    """The bound on the covariance of ``(x, y, R[, mu])`` (SI) at the true obstacle.

    Parameters
    ----------
    observations : list of Observation
        The frames an estimator uses (their loads are not read).
    centre : (float, float)
        True centre, m.
    radius : float
        True radius, m.
    mu : float
        True friction coefficient.
    noise : Noise
        Per-channel noise standard deviations.
    fit_mu : bool
        Whether ``mu`` is unknown too (a 4 x 4 bound).
    model : LookupModel, optional
        Default: a polished lookup model.

    Returns
    -------
    ndarray, shape (3, 3) or (4, 4)
        ``inf`` entries when the frames do not determine the parameters.
    """
    model = LookupModel(polish=True) if model is None else model
    anchor = anchor_for(observations[0])
    u = anchor.from_world(centre, radius)[0]
    if fit_mu:
        u = np.append(u, mu)
    problem = Residuals(observations, noise, model, anchor, None if fit_mu else mu)
    J = problem.jacobian(u, central=True)
    with np.errstate(all="ignore"):
        try:
            cov = np.linalg.inv(J.T @ J)
        except np.linalg.LinAlgError:
            cov = np.full((len(u), len(u)), np.inf)
    return anchor.covariance_to_world(u, cov)


def centre_rms_bound(bound: Array) -> float:
    """The least RMS centre error the bound allows, ``sqrt(var x + var y)``, m."""
    return float(np.sqrt(bound[0, 0] + bound[1, 1]))
