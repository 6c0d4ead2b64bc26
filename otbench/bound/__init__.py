"""Checks of Theorem 1's bound ``W_UB`` (eq. 7) against the true, certified Wasserstein distance.

Above the engine (:mod:`otbench.engine`) and the transport solvers (:mod:`otbench.transport`):
every exact W here is a :class:`~otbench.transport.TransportResult` of :func:`otbench.transport.solve`.

:mod:`.observer`   :class:`BoundObserver`, ``W^k(t)`` beside ``W_UB^k(t)`` inside the loop, and :func:`share_measures`
:mod:`.validate`   the bound-validation batch (``otbench validate-bound``): :func:`~.validate.validate_bound_batch`
:mod:`.team`       the team's measures and a bound on the team's W that holds after merges
:mod:`.trace`      ``otbench bound-trace``: Theorem 1 read literally at every step of one run
"""

from .observer import BoundObserver, BoundRecord, DEFINITIONS, share_measures

__all__ = ["BoundObserver", "BoundRecord", "DEFINITIONS", "share_measures"]
