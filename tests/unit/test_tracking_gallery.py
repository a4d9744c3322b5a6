"""Gallery management: distinct encodings only, random thinning to L_k, the ablations."""

from __future__ import annotations

import numpy as np
import pytest

from lookout.errors import ConfigError, DataError
from lookout.tracking.config import TrackerConfig
from lookout.tracking.gallery import Gallery


def _unit(rng: np.random.Generator, n: int, dim: int = 64) -> np.ndarray:
    v = rng.normal(size=(n, dim))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def test_only_distinct_encodings_are_added() -> None:
    base = np.eye(4)[0]
    g = Gallery(base, TrackerConfig(distinct_cost=0.05), np.random.default_rng(0))
    near = base + np.array([0.0, 0.1, 0.0, 0.0])  # cosine distance ~0.005
    assert not g.offer(near)
    assert g.offer(np.eye(4)[1])
    assert len(g) == 2
    assert g.enrollment_size == 1


def test_greedy_encodings_ablation_adds_duplicates() -> None:
    g = Gallery(np.eye(4)[0], TrackerConfig.ablated("greedy_encodings"), np.random.default_rng(0))
    assert g.offer(np.eye(4)[0])
    assert g.live_size == 1


def test_thinning_to_l_k_when_ten_percent_over() -> None:
    rng = np.random.default_rng(1)
    cfg = TrackerConfig(gallery_size=20, distinct_cost=0.0, frozen_enrollment=True)
    g = Gallery(_unit(rng, 2), cfg, np.random.default_rng(7))
    sizes = []
    for e in _unit(rng, 23):
        g.offer(e)
        sizes.append(g.live_size)
    assert sizes[:22] == list(range(1, 23))  # 22 = 20 * 1.1 is not yet over
    assert sizes[22] == 20
    assert g.enrollment_size == 2  # a frozen enrollment is never thinned


def test_the_paper_thins_the_whole_gallery_enrollment_included() -> None:
    rng = np.random.default_rng(1)
    cfg = TrackerConfig(gallery_size=20, distinct_cost=0.0)
    g = Gallery(_unit(rng, 2), cfg, np.random.default_rng(7))
    sizes = []
    for e in _unit(rng, 21):
        g.offer(e)
        sizes.append(len(g))
    assert sizes[:20] == list(range(3, 23))  # 22 = 20 * 1.1 is not yet over
    assert sizes[20] == 20
    assert g.enrollment_size + g.live_size == 20


def test_thinning_is_seeded_and_keeps_old_encodings_sometimes() -> None:
    rng = np.random.default_rng(2)
    offered = _unit(rng, 200)
    cfg = TrackerConfig(gallery_size=20, distinct_cost=0.0)

    def run(seed: int) -> np.ndarray:
        g = Gallery(offered[:1], cfg, np.random.default_rng(seed))
        for e in offered[1:]:
            g.offer(e)
        return g.encodings

    assert np.array_equal(run(3), run(3))
    assert not np.array_equal(run(3), run(4))
    kept = run(3)[1:]
    ages = [int(np.argmax(offered[1:] @ e)) for e in kept]
    assert min(ages) < 150  # a fading memory: not only the most recent encodings survive


def test_simple_history_keeps_the_last_l_encodings() -> None:
    rng = np.random.default_rng(3)
    offered = _unit(rng, 30)
    g = Gallery(offered[0], TrackerConfig(history="last_l", gallery_size=5), np.random.default_rng(0))
    for e in offered[1:]:
        g.offer(e)
    assert np.allclose(g.encodings[1:], offered[-5:], atol=1e-6)


def test_extended_enrollment_grows_the_frozen_set_with_distinct_encodings() -> None:
    g = Gallery(np.eye(3)[0], TrackerConfig(), np.random.default_rng(0))
    assert g.extend_enrollment(np.eye(3)[1])
    assert not g.extend_enrollment(np.eye(3)[1])
    assert g.enrollment_size == 2


def test_bad_encodings_are_rejected_with_a_clear_error() -> None:
    with pytest.raises(DataError, match="all zeros"):
        Gallery(np.zeros(4), TrackerConfig(), np.random.default_rng(0))
    g = Gallery(np.eye(4)[0], TrackerConfig(), np.random.default_rng(0))
    with pytest.raises(DataError, match="3 values"):
        g.offer(np.ones(3))


def test_config_rejects_bad_values_and_unknown_ablations() -> None:
    with pytest.raises(ConfigError, match="n_lowest"):
        TrackerConfig(n_lowest=0)
    with pytest.raises(ConfigError, match="unknown tracker variant"):
        TrackerConfig.ablated("nope")
