from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from tosd_track.metrics.matching import matching_metrics, roc_auc

# four objects in three groups (the first two are frames of one sequence), three queries
GALLERY = np.array([[1.0, 0.0], [0.8, 0.6], [0.0, 1.0], [0.6, 0.8]])
GROUP = np.array([0, 0, 1, 2])
QUERIES = np.array([[1.0, 0.0], [0.0, 1.0], [0.8, 0.6]])
OWNER = np.array([0, 2, 3])


def test_hand_computed_case() -> None:
    m = matching_metrics(GALLERY, QUERIES, OWNER, GROUP)
    # similarities: q0 [1, .8, 0, .6], q1 [0, .6, 1, .8], q2 [.8, 1, .6, .96]
    np.testing.assert_allclose(m.pos, [1.0, 1.0, 0.96])
    # negatives: objects of other groups only (q0's group-0 sibling g1 is neither)
    np.testing.assert_allclose(m.neg, [0.0, 0.6, 0.0, 0.6, 0.8, 0.8, 1.0, 0.6])
    assert m.gap == pytest.approx(2.96 / 3 - 4.4 / 8)
    # q2's own object (0.96) is beaten by g1 (1.0) of another group; the others rank first
    assert m.recall == {1: pytest.approx(2 / 3), 5: 1.0, 10: 1.0}
    # 24 pairs; the positives 1.0 tie with the negative 1.0 (misses) and 0.96 is below it
    assert m.auc == pytest.approx(21 / 24)


def test_recall_at_custom_k_and_no_negatives() -> None:
    m = matching_metrics(GALLERY, QUERIES, OWNER, GROUP, ks=(2,))
    assert m.recall == {2: 1.0}
    one = matching_metrics(GALLERY[:1], QUERIES[:1], OWNER[:1], GROUP[:1])
    assert len(one.neg) == 0 and np.isnan(one.gap) and np.isnan(one.auc)


scores = st.lists(st.integers(0, 6).map(lambda v: v / 6), min_size=1, max_size=30)


@given(scores, scores)
def test_auc_is_the_share_of_pairs_won(pos: list[float], neg: list[float]) -> None:
    # brute force over all (positive, negative) pairs; small integer grids make many ties
    wins = sum(p > n for p in pos for n in neg)
    assert roc_auc(pos, neg) == pytest.approx(wins / (len(pos) * len(neg)), abs=1e-12)


@given(st.integers(0, 2**31 - 1))
def test_matching_metrics_against_loops(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n, q, d = int(rng.integers(2, 9)), int(rng.integers(1, 12)), 3
    gallery = rng.integers(-2, 3, (n, d)).astype(float)  # coarse: ties between similarities
    queries = rng.integers(-2, 3, (q, d)).astype(float)
    group = rng.integers(0, 3, n)
    owner = rng.integers(0, n, q)
    m = matching_metrics(gallery, queries, owner, group)
    pos, neg, ranks = [], [], []
    for i in range(q):
        own = float(queries[i] @ gallery[owner[i]])
        pos.append(own)
        rivals = [float(queries[i] @ gallery[j]) for j in range(n) if group[j] != group[owner[i]]]
        neg += rivals
        ranks.append(sum(r > own for r in rivals))
    np.testing.assert_array_equal(m.pos, pos)
    np.testing.assert_array_equal(m.neg, neg)
    for k in (1, 5, 10):
        assert m.recall[k] == pytest.approx(np.mean([r < k for r in ranks]))
    if neg:
        wins = sum(p > x for p in pos for x in neg)
        assert m.auc == pytest.approx(wins / (len(pos) * len(neg)))
        assert m.gap == pytest.approx(np.mean(pos) - np.mean(neg))
