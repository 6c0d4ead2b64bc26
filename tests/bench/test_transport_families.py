"""Tests of otbench.bench.transport.families: seeded, documented problem generators."""

import numpy as np
import ot
import pytest

import otbench
from otbench.bound import BoundObserver
from otbench.transport import TransportProblem
from otbench.bench.transport.families import (
    DOTMARK_CLASSES,
    FAMILIES,
    cloud_instance,
    dotmark_image,
    dotmark_instance,
    inloop_instances,
    make_instances,
)


def _small_scenario():
    return otbench.paper_scenario().replace(N=200, M=150)


def _w(p):
    return float(ot.emd2(np.asarray(p.a), np.asarray(p.b), ot.dist(p.x, p.y, metric="euclidean"), numItermax=10**7))


@pytest.fixture(scope="module")
def inloop():
    return inloop_instances((20, 60, 80), scenario=_small_scenario())


def test_inloop_marginals_are_the_bound_checks_own(inloop):
    """W of each captured problem equals the W BoundObserver computes at the same step under the same reading."""
    sc = _small_scenario()
    samples = otbench.draw_samples(sc)
    observers = {r: BoundObserver.for_scenario(sc, samples, definition=r, every=20) for r in ("share", "trajectory", "team")}
    otbench.explore(sc, samples, observers=list(observers.values()))
    for inst in inloop:
        rec = observers[inst.params["reading"]].frame()
        row = rec[(rec.agent == 0) & (rec.step == inst.params["step"])]
        assert len(row) == 1, inst.id
        assert _w(inst.problem) == pytest.approx(float(row.w.iloc[0]), rel=1e-9, abs=1e-12), inst.id


def test_inloop_readings_have_the_documented_masses(inloop):
    """trajectory puts 1 - t/M at x_t against 1/N per sample; share and team have equal totals on both sides."""
    sc = _small_scenario()
    assert [i.family for i in inloop] == [f"inloop-{r}" for _ in range(3) for r in ("share", "trajectory", "team")]
    for inst in inloop:
        p, t = inst.problem, inst.params["t"]
        assert isinstance(p, TransportProblem) and inst.family in FAMILIES
        assert p.m == sc.N and inst.id.endswith(f"/t{t}")
        if inst.params["reading"] == "trajectory":
            assert p.total == pytest.approx(1.0)
            assert p.a[-1] == pytest.approx(1.0 - t / sc.M, abs=1.0 / sc.M)
            np.testing.assert_allclose(p.b, 1.0 / sc.N)
        assert p.a.sum() == pytest.approx(p.b.sum(), rel=1e-12)
    team = [i for i in inloop if i.params["reading"] == "team" and i.params["group"] > 1]
    assert team and all(i.problem.n > i.params["t"] + 1 for i in team)  # a merged group: every member's points


def test_inloop_refuses_a_step_the_agent_never_takes():
    """Asking for a step beyond the run's end is a ValueError that says how many steps the agent took."""
    with pytest.raises(ValueError, match="took only"):
        inloop_instances((10**6,), readings=("share",), scenario=_small_scenario().replace(M=20))
    with pytest.raises(ValueError, match="readings"):
        inloop_instances((5,), readings=("nope",), scenario=_small_scenario())


def test_generators_are_deterministic_with_stable_ids():
    """The same arguments give the same id and the same arrays; another seed gives other arrays."""
    for make in (lambda s: cloud_instance("uniform", 50, seed=s), lambda s: cloud_instance("gmm", 50, 70, seed=s),
                 lambda s: dotmark_instance("GRFmoderate", 16, seed=s)):
        a, b, c = make(0), make(0), make(1)
        assert a.id == b.id and a.digest() == b.digest()
        assert a.id != c.id and a.digest() != c.digest()
    inst = cloud_instance("gmm", 50, 70, seed=3)
    assert inst.id == "gmm/n50-m70/s3" and (inst.problem.n, inst.problem.m) == (50, 70) and inst.size == 70


def test_clouds_stay_in_the_domain_with_uniform_masses():
    """Both cloud families lie in the 1500 x 1800 domain, masses 1/n and 1/m."""
    for fam in ("uniform", "gmm"):
        p = cloud_instance(fam, 300, 200, seed=5).problem
        for pts in (p.x, p.y):
            assert pts.min() >= 0 and pts[:, 0].max() <= 1500 and pts[:, 1].max() <= 1800
        np.testing.assert_allclose(p.a, 1 / 300)
        np.testing.assert_allclose(p.b, 1 / 200)


def test_dotmark_classes_are_distinct_non_negative_images():
    """Every class gives a non-negative image; the three GRF smoothness levels differ in roughness as named."""
    for cls in DOTMARK_CLASSES:
        img = dotmark_image(cls, 32, seed=0)
        assert img.shape == (32, 32) and img.min() >= 0 and img.sum() > 0, cls
    rough = [np.abs(np.diff(dotmark_image(c, 64), axis=0)).mean() / dotmark_image(c, 64).std()
             for c in ("GRFrough", "GRFmoderate", "GRFsmooth")]
    assert rough[0] > rough[1] > rough[2]
    assert set(np.unique(dotmark_image("Shapes", 32))) <= {0.0, 1.0}
    p = dotmark_instance("Shapes", 32).problem
    assert p.n < 32 * 32 and p.total == pytest.approx(1.0)  # zero pixels left out


def test_make_instances_dispatches_and_checks():
    """make_instances gives one pair per DOTmark class, one cloud per size, and refuses unknown families."""
    insts = make_instances("dotmark", 16)
    assert [i.params["cls"] for i in insts] == list(DOTMARK_CLASSES)
    assert len({i.id for i in insts}) == len(insts)
    assert make_instances("uniform", 40)[0].problem.n == 40
    with pytest.raises(ValueError, match="family"):
        make_instances("nope", 10)
