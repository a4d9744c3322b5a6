"""The look-alike measure: a target told from the other people of its take by three rules."""

from __future__ import annotations

import numpy as np

from lookout.bench.lookalike import measure, ridge_weights


def _rows(rng: np.random.Generator, centre: np.ndarray, n: int, noise: float) -> list[np.ndarray]:
    v = centre + rng.normal(scale=noise, size=(n, len(centre)))
    return list(v / np.linalg.norm(v, axis=1, keepdims=True))


def test_a_distinct_target_is_separated_by_every_rule() -> None:
    rng = np.random.default_rng(0)
    target, other = np.eye(8)[0], np.eye(8)[1]
    targets = [(i, r) for i, r in enumerate(_rows(rng, target, 100, 0.05))]
    others = [(i, r) for i, r in enumerate(_rows(rng, other, 100, 0.05))]
    result = measure(targets, others, frames=100)
    assert result["absolute"] == 1.0
    assert result["contrast"] == 1.0
    assert result["ridge"] == 1.0


def test_too_few_people_early_gives_no_score() -> None:
    rng = np.random.default_rng(1)
    targets = [(i, r) for i, r in enumerate(_rows(rng, np.eye(4)[0], 10, 0.05))]
    result = measure(targets, [(9, np.eye(4)[1])], frames=10)
    assert result["others"] == 1
    assert result["contrast"] is None


def test_ridge_scores_positives_above_negatives_on_its_own_data() -> None:
    rng = np.random.default_rng(2)
    pos = np.array(_rows(rng, np.eye(6)[0] + np.eye(6)[1], 20, 0.2))
    neg = np.array(_rows(rng, np.eye(6)[1], 30, 0.2))
    w = ridge_weights(pos, neg)
    assert (pos @ w[:-1] + w[-1]).mean() > 0 > (neg @ w[:-1] + w[-1]).mean()
