"""A controller of several joints: one :class:`~.controller.Controller` an axis, each its law
and layers, in the axes' own coordinates (eq. (D1)).

With C the stage's static coupling (piezo_control.plant.coupling, eq. (C1)) identified as
C_hat, what the sensors read is m = C x; the axes' own displacements are D m, D = C_hat^-1,
and to read r they must make D r. So each axis's controller steps on the decoupled
reference and measurement

    r'_i = (D r)_i  (xm, xm', xm'' alike),    m'_i = (D m)_i                          (D1)

and what is left of the coupling (the coupled mode's dynamics, an error of C_hat) is a
disturbance of each axis, periodic in the frame of a scan: each axis's learning (eq. (L1)-(L5))
learns it with the rest. D = I controls each axis on its own.

:func:`decoupled` is (D1), the one implementation: the offline :class:`MultiAxisController`
and the node's runtime of several joints (:mod:`.joints_runtime`) both apply it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from piezo_control.control.controller import Controller


def decoupling_matrix(coupling: Sequence[float] | np.ndarray | None, n: int) -> np.ndarray:
    """D = C_hat^-1 of eq. (D1) for ``n`` axes.

    Parameters
    ----------
    coupling : sequence of float, numpy.ndarray or None
        C_hat, n x n or its n*n values row-major; [1.0] or None: no coupling (D = I).
    n : int
        The axes.

    Returns
    -------
    numpy.ndarray
        D, n x n.

    Raises
    ------
    ValueError
        C_hat not n x n, not finite or singular.
    """
    if coupling is None or np.size(coupling) == 1:
        return np.eye(n)
    matrix = np.asarray(coupling, dtype=float)
    if matrix.size != n * n or not np.all(np.isfinite(matrix)) or abs(
            np.linalg.det(matrix.reshape(n, n))) < 1e-6:
        raise ValueError(f"coupling {matrix.ravel().tolist()} is no invertible {n} x {n} matrix")
    return np.linalg.inv(matrix.reshape(n, n))


def decoupled(decoupling: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Eq. (D1): the axes' own values D v of the sensors' (or the references') v.

    Parameters
    ----------
    decoupling : numpy.ndarray
        D, n x n.
    values : numpy.ndarray
        A row an axis: n readings [m], or n x 3 references (xm, xm', xm'' alike).

    Returns
    -------
    numpy.ndarray
        D values, of the shape of ``values``.
    """
    return decoupling @ values


class MultiAxisController:
    """One Controller an axis behind the decoupling (D1).

    Parameters
    ----------
    configs : sequence of mapping
        Each axis's controller parameters over the defaults (as :class:`Controller` takes).
    decoupling : array_like or None, optional
        D of (D1), n x n; None: the identity (no compensation).
    """

    def __init__(self, configs: Sequence[Mapping[str, Any]],
                 decoupling: np.ndarray | None = None) -> None:
        self.axes = [Controller(config) for config in configs]
        n = len(self.axes)
        d = np.eye(n) if decoupling is None else np.asarray(decoupling, dtype=float)
        if d.shape != (n, n) or not np.all(np.isfinite(d)):
            raise ValueError(f"the decoupling must be a finite {n} x {n} matrix")
        self.decoupling = d

    def step(self, references: np.ndarray, measured: np.ndarray, dt: float) -> np.ndarray:
        """One command an axis from one sample of each (eq. (D1)).

        Parameters
        ----------
        references : numpy.ndarray
            n x 3: axis i's xm [m], xm' [m/s], xm'' [m/s^2].
        measured : numpy.ndarray
            The n sensors' readings [m].
        dt : float
            The time since the last sample [s].

        Returns
        -------
        numpy.ndarray
            The n commands [V].
        """
        own_references = decoupled(self.decoupling, references)
        own = decoupled(self.decoupling, measured)
        return np.array([axis.step(tuple(own_references[i]), float(own[i]), dt)
                         for i, axis in enumerate(self.axes)])

    def reset(self) -> None:
        """Every axis's controller reset (:meth:`Controller.reset`)."""
        for axis in self.axes:
            axis.reset()
