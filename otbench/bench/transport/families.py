"""Seeded generators of transport problems for the transport bench (``docs/transport-families.md``).

Every generator is deterministic in its arguments and returns
:class:`FamilyInstance` objects: a :class:`~otbench.transport.TransportProblem`
(Euclidean cost, W1) with a stable ``id`` (the same arguments give the same id
and the same arrays on any machine) and its ``family`` name.

Families
--------
``inloop-share``, ``inloop-trajectory``, ``inloop-team`` (:func:`inloop_instances`)
    ``W^k(t)`` captured from a real exploration of the paper's map
    (:func:`otbench.explore` on :func:`otbench.paper_scenario`), at several
    steps ``t`` of one agent, under each reading of ``docs/bound.md``. The
    marginals are built by :class:`otbench.bound.BoundObserver`'s own
    bookkeeping and :func:`otbench.bound.share_measures`, as the bound check
    builds them.
``uniform``, ``gmm`` (:func:`cloud_instance`)
    Two independent clouds of ``n`` points with uniform masses: uniform in the
    paper's 1500 x 1800 domain, or drawn from two random four-component
    Gaussian mixtures in that domain.
``dotmark`` (:func:`dotmark_instance`)
    Pairs of grey-value images of one class at ``r x r`` pixels, each image a
    measure on its pixel centres (pixel units). The classes of Schrieber,
    Schuhmacher & Gottschlich (2017), *DOTmark -- a benchmark for discrete
    optimal transport*, **regenerated here from the paper's description; these
    are not DOTmark's image files** (:data:`DOTMARK_CLASSES`; the photographic
    classes ClassicImages and Microscopy cannot be regenerated and are absent).
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from ..._checks import check_choice, check_int
from ...errors import InputError

__all__ = [
    "FamilyInstance", "FAMILIES", "INLOOP_READINGS", "DOTMARK_CLASSES", "CLOUD_DOMAIN",
    "inloop_instances", "cloud_instance", "dotmark_image", "dotmark_instance", "make_instances",
]

#: The readings of ``docs/bound.md`` (one in-loop family each).
INLOOP_READINGS = ("share", "trajectory", "team")

#: Every family name.
FAMILIES = tuple(f"inloop-{r}" for r in INLOOP_READINGS) + ("uniform", "gmm", "dotmark")

#: The regenerated DOTmark classes, in the paper's order.
DOTMARK_CLASSES = ("WhiteNoise", "GRFrough", "GRFmoderate", "GRFsmooth", "LogGRF", "LogitGRF", "CauchyDensity",
                   "Shapes")

#: The paper's domain (width, height), where the point clouds live.
CLOUD_DOMAIN = (1500.0, 1800.0)

# correlation length of the Gaussian random fields, as a fraction of the image side
_GRF_LENGTH = {"GRFrough": 1 / 64, "GRFmoderate": 1 / 16, "GRFsmooth": 1 / 4, "LogGRF": 1 / 8, "LogitGRF": 1 / 8}


@dataclass(frozen=True, eq=False)
class FamilyInstance:
    """One generated problem.

    Attributes
    ----------
    id : str
        Stable identifier, e.g. ``"uniform/n1600/s0"``.
    family : str
        One of :data:`FAMILIES`.
    problem : TransportProblem
        The problem (Euclidean cost).
    params : mapping
        The generator's arguments and what was found while generating (e.g. the
        exploration step of a captured problem), read-only.
    """

    id: str
    family: str
    problem: Any
    params: MappingProxyType = field(default_factory=lambda: MappingProxyType({}))

    @property
    def size(self) -> int:
        """``max(n, m)``: the size used for the bench's x axis and size classes."""
        return int(max(self.problem.n, self.problem.m))

    def digest(self) -> str:
        """SHA-1 of the four arrays (to check that a generator is deterministic)."""
        h = hashlib.sha1()
        p = self.problem
        for arr in (p.x, p.a, p.y, p.b):
            h.update(np.ascontiguousarray(arr, dtype=np.float64).tobytes())
        return h.hexdigest()


def _problem(x, a, y, b):
    from ...transport.problem import TransportProblem

    return TransportProblem(x=np.asarray(x, np.float64), a=np.asarray(a, np.float64),
                            y=np.asarray(y, np.float64), b=np.asarray(b, np.float64))


def _instance(id_: str, family: str, x, a, y, b, **params) -> FamilyInstance:
    return FamilyInstance(id_, family, _problem(x, a, y, b), MappingProxyType(dict(params)))


# ---------------------------------------------------------------------------
# (a) in-loop: W^k(t) of a real exploration


class _Done(Exception):
    """Raised by the capturing observer once every requested step is taken."""


def _reading_measures(obs, state, definition: str):
    """The LP of ``definition`` at this agent-step, in units, as :class:`~otbench.bound.BoundObserver` builds it.

    Returns ``(x, a, b)`` with ``a`` restricted to its positive entries (as the
    bound check does) and ``b`` on all ``N`` samples.
    """
    from ...bound import share_measures

    k = state.agent
    if definition == "share":
        x, a, b = obs._measures(k, state)
    elif definition == "team":
        parts = [obs._measures(q, state) for q in state.group]
        x = np.vstack([p[0] for p in parts])
        a = np.concatenate([p[1] for p in parts])
        b = sum(p[2] for p in parts)
    else:  # trajectory: Assumption 1 against the whole reference
        x, a, _ = share_measures(np.asarray(obs.paths[k]), np.asarray(state.views[k]), obs.handed[k], obs.N)
        a[-1] = obs.M * obs.N - int(a[:-1].sum())
        b = np.full(obs.N, obs.M, dtype=np.int64)
    keep = a > 0
    return np.array(x[keep], dtype=np.float64), np.array(a[keep]), np.array(b)


def _check_inloop(steps, readings, agent, sc) -> tuple[list[int], tuple[str, ...], int]:
    """``steps`` (sorted, distinct), ``readings`` and ``agent`` checked against the scenario ``sc``."""
    steps = sorted({check_int("steps (each)", t, low=1) for t in steps})
    if not steps:
        raise InputError("steps must hold at least one step t >= 1")
    readings = tuple(readings)
    for r in readings:
        check_choice("readings (each)", r, INLOOP_READINGS)
    if not readings or len(set(readings)) != len(readings):
        raise InputError(f"readings must be distinct names among {', '.join(INLOOP_READINGS)}; got {list(readings)}")
    agent = check_int("agent", agent, low=0, high=sc.n_agents - 1)
    return steps, readings, agent


def _capture_inloop(sc, steps: list[int], readings: tuple[str, ...], agent: int) -> list[FamilyInstance]:
    """Run the exploration, keeping each reading's LP after agent ``agent``'s steps ``steps``, then stopping."""
    from ...bound import BoundObserver
    from ...engine import explore
    from ...scenario import draw_samples

    samples = draw_samples(sc)
    obs = BoundObserver.for_scenario(sc, samples, every=10**12)  # bookkeeping only: never solves
    unit = 1.0 / (sc.M * sc.N)
    tag = f"N{sc.N}-M{sc.M}-seed{sc.seed}"
    out: list[FamilyInstance] = []
    pending = list(steps)

    def observe(state) -> None:
        obs(state)
        if state.agent != agent:
            return
        t = len(obs.paths[agent]) - 1
        if t != pending[0]:
            return
        pending.pop(0)
        for r in readings:
            x, a, b = _reading_measures(obs, state, r)
            out.append(_instance(f"inloop-{r}/{tag}/a{agent}/t{t}", f"inloop-{r}", x, a * unit, samples, b * unit,
                                 reading=r, t=t, step=int(state.step), agent=agent, group=len(state.group),
                                 N=sc.N, M=sc.M, seed=sc.seed))
        if not pending:
            raise _Done

    try:
        explore(sc, samples, observers=[observe])
    except _Done:
        pass
    if pending:
        taken = len(obs.paths[agent]) - 1
        raise InputError(f"steps: agent {agent} took only {taken} steps in this run; got steps up to {max(steps)}")
    return out


def inloop_instances(steps: Sequence[int] = (250, 500, 1000), *, readings: Sequence[str] = INLOOP_READINGS,
                     scenario=None, agent: int = 0) -> list[FamilyInstance]:
    """``W^k(t)`` problems captured from one real exploration of the paper's map.

    One run of :func:`otbench.explore` (greedy solver) is watched by a
    :class:`otbench.bound.BoundObserver` that never solves (its bookkeeping of
    each agent's robot points and hand-outs is used as it is); after agent
    ``agent``'s ``t``-th step, for each ``t`` of ``steps``, the LP of each
    reading (``docs/bound.md``) is kept:

    * ``share``: the agent's robot points (``1/M`` each, less on a partial last
      step) plus its view's remaining mass at ``x_t``, against its share
      ``h^k + n^k_t`` of the samples;
    * ``trajectory``: Assumption 1's ``mu_t`` (unspent ``1 - t/M`` at ``x_t``)
      against all ``N`` samples at ``1/N`` -- one point holds most of the mass;
    * ``team``: the sum of the ``share`` measures over the agent's contact group.

    Masses are the exact integer units converted to floats (unit ``1/(M N)``);
    robot points of zero mass are dropped, zero-mass samples kept (as the bound
    check does). The run ends once the last step is captured.

    Parameters
    ----------
    steps : sequence of int
        Steps ``t >= 1`` of agent ``agent``.
    readings : sequence of str
        Any of :data:`INLOOP_READINGS`.
    scenario : Scenario, optional
        Default :func:`otbench.paper_scenario` (seed 36, ``N = 1600``, ``M = 3000``).
    agent : int
        The agent whose steps are captured (0: the paper's red agent).

    Returns
    -------
    list of FamilyInstance
        Ordered by step, then reading; ids ``"inloop-<reading>/N<N>-M<M>-seed<s>/a<k>/t<t>"``.
        ``params`` holds ``step`` (the global exploration step), ``t``,
        ``group`` (the contact group's size) and the scenario's ``N``, ``M``, ``seed``.

    Raises
    ------
    ValueError
        Bad ``steps``, ``readings`` or ``agent``, or the agent finished before
        the largest step (the message gives how many steps it took).
    """
    from ...scenario import paper_scenario

    sc = paper_scenario() if scenario is None else scenario
    steps, readings, agent = _check_inloop(steps, readings, agent, sc)
    return _capture_inloop(sc, steps, readings, agent)


# ---------------------------------------------------------------------------
# (b) point clouds


def _seed(*parts) -> np.random.Generator:
    """A generator seeded by a hash of ``parts`` (stable across machines and runs)."""
    digest = hashlib.sha256(repr(parts).encode()).digest()
    return np.random.default_rng(int.from_bytes(digest[:8], "little"))


def _random_gmm(rng: np.random.Generator, n: int, components: int = 4) -> np.ndarray:
    """``n`` points of a random mixture in :data:`CLOUD_DOMAIN` (truncated by redrawing)."""
    w, h = CLOUD_DOMAIN
    means = rng.uniform((0.1 * w, 0.1 * h), (0.9 * w, 0.9 * h), size=(components, 2))
    sds = rng.uniform(0.03, 0.12, size=(components, 2)) * np.array([w, h])
    weights = rng.dirichlet(np.full(components, 2.0))
    out = np.empty((0, 2))
    while len(out) < n:
        k = rng.choice(components, size=2 * n, p=weights)
        p = means[k] + rng.standard_normal((2 * n, 2)) * sds[k]
        p = p[(p[:, 0] >= 0) & (p[:, 0] <= w) & (p[:, 1] >= 0) & (p[:, 1] <= h)]
        out = np.vstack([out, p])
    return out[:n]


def cloud_instance(family: str, n: int, m: int | None = None, *, seed: int = 0) -> FamilyInstance:
    """Two independent point clouds with uniform masses (``1/n`` and ``1/m``).

    Parameters
    ----------
    family : {"uniform", "gmm"}
        ``uniform``: both clouds uniform in :data:`CLOUD_DOMAIN`. ``gmm``: the
        source from one random four-component Gaussian mixture, the target from
        another (means uniform in the inner 80 % of the domain, per-axis standard
        deviations 3-12 % of its side, Dirichlet(2) weights), truncated to the
        domain.
    n, m : int
        Source and target sizes (``m`` defaults to ``n``; with ``n == m`` the
        assignment special case applies).
    seed : int

    Returns
    -------
    FamilyInstance
        id ``"<family>/n<n>-m<m>/s<seed>"``.
    """
    check_choice("family", family, ("uniform", "gmm"))
    n = check_int("n", n, low=1)
    m = n if m is None else check_int("m", m, low=1)
    seed = check_int("seed", seed, low=0)
    rng = _seed(family, n, m, seed)
    if family == "uniform":
        x = rng.uniform((0.0, 0.0), CLOUD_DOMAIN, size=(n, 2))
        y = rng.uniform((0.0, 0.0), CLOUD_DOMAIN, size=(m, 2))
    else:
        x = _random_gmm(rng, n)
        y = _random_gmm(rng, m)
    return _instance(f"{family}/n{n}-m{m}/s{seed}", family, x, np.full(n, 1.0 / n), y, np.full(m, 1.0 / m),
                     n=n, m=m, seed=seed)


# ---------------------------------------------------------------------------
# (c) DOTmark-style images (regenerated, not DOTmark's files)


def _grf(rng: np.random.Generator, r: int, length: float) -> np.ndarray:
    """A standardised stationary Gaussian random field on an ``r x r`` grid (periodic, by FFT).

    White noise filtered with a Gaussian kernel of standard deviation
    ``length * r`` pixels: a squared-exponential covariance with that length.
    """
    noise = rng.standard_normal((r, r))
    k = np.fft.fftfreq(r)
    kk = k[:, None] ** 2 + k[None, :] ** 2
    s = max(length * r, 0.5)
    field_ = np.real(np.fft.ifft2(np.fft.fft2(noise) * np.exp(-2.0 * np.pi**2 * s**2 * kk)))
    sd = field_.std()
    return (field_ - field_.mean()) / (sd if sd > 0 else 1.0)


def _shape(rng: np.random.Generator, r: int) -> np.ndarray:
    """A binary image of one random filled shape (disc, ellipse, rectangle, triangle or annulus)."""
    c = (np.arange(r) + 0.5) / r
    X, Y = np.meshgrid(c, c, indexing="xy")
    kind = int(rng.integers(5))
    cx, cy = rng.uniform(0.3, 0.7, size=2)
    size = rng.uniform(0.15, 0.3)
    if kind == 0:
        img = (X - cx) ** 2 + (Y - cy) ** 2 <= size**2
    elif kind == 1:
        ang = rng.uniform(0, np.pi)
        u = (X - cx) * np.cos(ang) + (Y - cy) * np.sin(ang)
        v = -(X - cx) * np.sin(ang) + (Y - cy) * np.cos(ang)
        img = (u / size) ** 2 + (v / (0.5 * size)) ** 2 <= 1.0
    elif kind == 2:
        hw, hh = size * rng.uniform(0.5, 1.0, size=2)
        img = (np.abs(X - cx) <= hw) & (np.abs(Y - cy) <= hh)
    elif kind == 3:
        v = rng.uniform(0.1, 0.9, size=(3, 2))
        img = _in_triangle(X, Y, v)
    else:
        d2 = (X - cx) ** 2 + (Y - cy) ** 2
        img = (d2 <= size**2) & (d2 >= (0.5 * size) ** 2)
    if not img.any():  # (a degenerate triangle) -- keep the image a measure
        img[r // 2, r // 2] = True
    return img.astype(np.float64)


def _in_triangle(X, Y, v) -> np.ndarray:
    def side(p, q):
        return (X - q[0]) * (p[1] - q[1]) - (p[0] - q[0]) * (Y - q[1])

    d1, d2, d3 = side(v[0], v[1]), side(v[1], v[2]), side(v[2], v[0])
    neg = (d1 < 0) | (d2 < 0) | (d3 < 0)
    pos = (d1 > 0) | (d2 > 0) | (d3 > 0)
    return ~(neg & pos)


def dotmark_image(cls: str, resolution: int, *, seed: int = 0, index: int = 0) -> np.ndarray:
    """One regenerated DOTmark-style image (non-negative, not all zero), shape ``(r, r)``.

    Our reading of the classes of Schrieber, Schuhmacher & Gottschlich (2017)
    (the paper describes them in words; the parameters below are ours):

    ``WhiteNoise``
        i.i.d. uniform values on [0, 1) per pixel.
    ``GRFrough``, ``GRFmoderate``, ``GRFsmooth``
        a stationary Gaussian random field (squared-exponential covariance,
        correlation length 1/64, 1/16, 1/4 of the side), shifted by its minimum
        so that it is non-negative.
    ``LogGRF``
        ``exp`` of a standardised field (length 1/8): a log-normal field.
    ``LogitGRF``
        the logistic function of a standardised field (length 1/8).
    ``CauchyDensity``
        a sum of 1-3 bivariate Cauchy densities (random centres in the image,
        random scales 2-15 % of the side, random weights), evaluated at the pixels.
    ``Shapes``
        one random filled shape on a zero background (disc, ellipse, rectangle,
        triangle or annulus), values 0 or 1.
    """
    check_choice("cls", cls, DOTMARK_CLASSES)
    r = check_int("resolution", resolution, low=2, high=4096)
    rng = _seed("dotmark", cls, r, check_int("seed", seed, low=0), check_int("index", index, low=0))
    if cls == "WhiteNoise":
        return rng.random((r, r))
    if cls in ("GRFrough", "GRFmoderate", "GRFsmooth"):
        g = _grf(rng, r, _GRF_LENGTH[cls])
        return g - g.min()
    if cls == "LogGRF":
        return np.exp(_grf(rng, r, _GRF_LENGTH[cls]))
    if cls == "LogitGRF":
        return 1.0 / (1.0 + np.exp(-_grf(rng, r, _GRF_LENGTH[cls])))
    if cls == "CauchyDensity":
        c = (np.arange(r) + 0.5) / r
        X, Y = np.meshgrid(c, c, indexing="xy")
        img = np.zeros((r, r))
        for _ in range(int(rng.integers(1, 4))):
            mx, my = rng.uniform(0, 1, size=2)
            s = rng.uniform(0.02, 0.15)
            img += rng.uniform(0.5, 1.0) * s / (2 * np.pi * ((X - mx) ** 2 + (Y - my) ** 2 + s**2) ** 1.5)
        return img
    return _shape(rng, r)


def dotmark_instance(cls: str, resolution: int, *, seed: int = 0, pair: int = 0) -> FamilyInstance:
    """W between two regenerated DOTmark-style images of class ``cls`` (:func:`dotmark_image`).

    Each image is a measure on its pixel centres ``(col, row)`` in pixel
    units, mass proportional to the grey value and summing to 1; pixels of zero
    value are left out (so ``Shapes`` images are supported on their shape).
    The two images are images ``2 * pair`` and ``2 * pair + 1`` of the class.

    Returns
    -------
    FamilyInstance
        family ``"dotmark"``, id ``"dotmark/<cls>/r<r>/s<seed>p<pair>"``.
    """
    r = check_int("resolution", resolution, low=2, high=4096)
    pair = check_int("pair", pair, low=0)
    cols, rows = np.meshgrid(np.arange(r, dtype=np.float64), np.arange(r, dtype=np.float64), indexing="xy")
    grid = np.column_stack([cols.ravel(), rows.ravel()])
    parts = []
    for index in (2 * pair, 2 * pair + 1):
        img = dotmark_image(cls, r, seed=seed, index=index).ravel()
        keep = img > 0
        parts.append((grid[keep], img[keep] / img[keep].sum()))
    (x, a), (y, b) = parts
    return _instance(f"dotmark/{cls}/r{r}/s{seed}p{pair}", "dotmark", x, a, y, b, cls=cls, resolution=r, seed=seed,
                     pair=pair)


# ---------------------------------------------------------------------------
# One entry point for the bench


def make_instances(family: str, size: int, *, seed: int = 0, scenario=None,
                   classes: Sequence[str] = DOTMARK_CLASSES) -> list[FamilyInstance]:
    """The instances of ``family`` at ``size``.

    Parameters
    ----------
    family : str
        One of :data:`FAMILIES`.
    size : int
        ``uniform``, ``gmm``: ``n = m = size``. ``dotmark``: the resolution
        ``r`` (``r x r`` pixels), one pair per class of ``classes``. In-loop
        families: the step ``t`` of agent 0 (the source has about ``t`` points,
        or a group's worth for ``team``; the target the scenario's ``N``).
    seed : int
        Cloud and image seed (in-loop: the scenario's own seed is used).
    scenario : Scenario, optional
        In-loop only (default :func:`otbench.paper_scenario`).
    classes : sequence of str
        DOTmark classes (default all of :data:`DOTMARK_CLASSES`).

    Returns
    -------
    list of FamilyInstance
    """
    check_choice("family", family, FAMILIES)
    size = check_int("size", size, low=1)
    if family.startswith("inloop-"):
        return inloop_instances((size,), readings=(family.removeprefix("inloop-"),), scenario=scenario)
    if family in ("uniform", "gmm"):
        return [cloud_instance(family, size, seed=seed)]
    return [dotmark_instance(c, size, seed=seed) for c in classes]
