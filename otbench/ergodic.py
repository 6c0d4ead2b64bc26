"""The cosine basis, Sobolev weights and ergodic metric of Mathew & Mezić (2011).

Mathew & Mezić, "Metrics for ergodicity and design of ergodic dynamics for
multi-agent systems", Physica D 240 (2011) 432-442 (Spectral Multiscale
Coverage). On the rectangle ``[0, L1] x [0, L2]`` the basis functions are

.. math:: f_k(x) = \\frac{1}{h_k} \\cos\\frac{k_1 \\pi x_1}{L_1} \\cos\\frac{k_2 \\pi x_2}{L_2},
          \\qquad k \\in \\{0, \\dots, K-1\\}^2,

with ``h_k`` making ``f_k`` unit-norm on the rectangle rescaled to the unit
square (so the metric is dimensionless and does not depend on the domain's
units). The ergodic metric of a trajectory with time-averaged coefficients
``c_k`` against a map with coefficients ``phi_k`` is

.. math:: \\Phi = \\sum_k \\Lambda_k |c_k - \\phi_k|^2, \\qquad \\Lambda_k = (1 + \\lVert k \\rVert^2)^{-3/2}

(the Sobolev weights, ``s = (n + 1) / 2`` with ``n = 2``), ``k`` the integer
mode index. The map's coefficients are the samples' mean of ``f_k`` (the
empirical map every strategy sees), a Monte-Carlo estimate of the mixture's.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .errors import InputError

__all__ = ["FourierBasis", "ergodic_metric"]


@dataclass(frozen=True)
class FourierBasis:
    """The first ``K x K`` cosine modes on ``[0, width] x [0, height]``.

    Parameters
    ----------
    domain : (float, float)
        Width and height.
    K : int
        Modes per axis (default 20, as ``MurpheyLab/ergodic-control-sandbox``).
    """

    domain: tuple[float, float]
    K: int = 20
    weights: np.ndarray = field(init=False, repr=False)
    _h: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if not isinstance(self.K, int) or isinstance(self.K, bool) or self.K < 1:
            raise InputError(f"K must be an integer >= 1, got {self.K!r}")
        L1, L2 = (float(v) for v in self.domain)
        if not (L1 > 0 and L2 > 0):
            raise InputError(f"domain must have width and height > 0, got {self.domain!r}")
        k = np.arange(self.K)
        k1, k2 = np.meshgrid(k, k, indexing="ij")
        lam = (1.0 + k1 ** 2 + k2 ** 2) ** -1.5
        # ||cos(k pi u)||^2 on [0, 1] is 1 for k = 0 and 1/2 otherwise
        h = np.sqrt(np.where(k1 > 0, 0.5, 1.0) * np.where(k2 > 0, 0.5, 1.0))
        object.__setattr__(self, "domain", (L1, L2))
        object.__setattr__(self, "weights", lam)
        object.__setattr__(self, "_h", h)

    def _args(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        P = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        k = np.arange(self.K) * np.pi
        return np.outer(P[:, 0] / self.domain[0], k), np.outer(P[:, 1] / self.domain[1], k)

    def values(self, points) -> np.ndarray:
        """``f_k`` at each point: shape ``(n, K, K)``."""
        a1, a2 = self._args(points)
        return np.cos(a1)[:, :, None] * np.cos(a2)[:, None, :] / self._h

    def coefficients(self, points) -> np.ndarray:
        """The mean of ``f_k`` over the points (uniform weights): shape ``(K, K)``."""
        P = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        if len(P) == 0:
            raise InputError("coefficients need at least one point")
        a1, a2 = self._args(P)
        return np.einsum("ni,nj->ij", np.cos(a1), np.cos(a2)) / len(P) / self._h

    def gradient(self, point) -> np.ndarray:
        """``grad f_k`` at one point (domain units): shape ``(2, K, K)``."""
        a1, a2 = self._args(point)
        k = np.arange(self.K) * np.pi
        c1, c2, s1, s2 = np.cos(a1[0]), np.cos(a2[0]), np.sin(a1[0]), np.sin(a2[0])
        g1 = -(k * s1 / self.domain[0])[:, None] * c2[None, :]
        g2 = -c1[:, None] * (k * s2 / self.domain[1])[None, :]
        return np.stack([g1, g2]) / self._h


def ergodic_metric(basis: FourierBasis, points, samples) -> float:
    """``Phi = sum_k Lambda_k |c_k - phi_k|^2`` of the points (uniform weights) against the samples."""
    c = basis.coefficients(points)
    phi = basis.coefficients(samples)
    return float(np.sum(basis.weights * (c - phi) ** 2))
