"""Who is in contact (eq. 9): the contact graph of agents at given positions, and the group an agent exchanges with.

Below the engine and the result: the engine's exchange (:mod:`otbench.engine.contact`, which merges the views)
and the result's bound at ``T`` (:meth:`otbench.result.ExplorationResult.final_w_ub`) both use it.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .errors import InputError

__all__ = ["neighbours_of", "component_of", "contact_group"]


#: The distance between agents: the C library's ``hypot``, as every other distance in the
#: package (numpy's and the compiled kernels'). Python's ``math.hypot`` has an algorithm of its
#: own and differs in the last bit for about 0.6 % of inputs, which flips ``d == r_comm``.
_hypot = np.hypot


def neighbours_of(k: int, positions: Sequence[tuple[float, float]], present: Sequence[bool], r_comm: float) -> list[int]:
    """Agents ``q != k`` that are present and within ``r_comm`` of agent ``k`` (``d_kq <= r_comm``)."""
    xk, yk = positions[k]
    return [
        q
        for q, (x, y) in enumerate(positions)
        if q != k and present[q] and _hypot(x - xk, y - yk) <= r_comm
    ]


def component_of(k: int, positions: Sequence[tuple[float, float]], present: Sequence[bool], r_comm: float) -> list[int]:
    """Agent ``k``'s connected component of the contact graph, sorted (relay)."""
    seen = {k}
    frontier = [k]
    while frontier:
        nxt = []
        for a in frontier:
            for q in neighbours_of(a, positions, present, r_comm):
                if q not in seen:
                    seen.add(q)
                    nxt.append(q)
        frontier = nxt
    return sorted(seen)


def contact_group(
    k: int, positions: Sequence[tuple[float, float]], present: Sequence[bool], r_comm: float, comm: str
) -> list[int]:
    """The agents whose views agent ``k`` exchanges with at the start of its turn.

    ``"relay"``: its connected component; ``"pairwise"``: itself and its direct
    neighbours; ``"off"``: itself alone. The list is sorted and contains ``k``.
    """
    if comm == "off":
        return [k]
    if comm == "relay":
        return component_of(k, positions, present, r_comm)
    if comm == "pairwise":
        return sorted([k, *neighbours_of(k, positions, present, r_comm)])
    raise InputError(f"comm must be 'relay', 'pairwise' or 'off', got {comm!r}")
