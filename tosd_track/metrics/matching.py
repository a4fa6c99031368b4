"""Descriptor matching figures: how well queries (views of objects) find their own object in a
gallery of objects, by the cosine similarity of unit descriptors.

* positives: each query and the object it is a view of; negatives: each query and every object
  of another group (a group is a sequence, whose frames all show the same target, so they are
  neither negatives nor rivals of each other);
* gap: mean positive similarity minus mean negative similarity;
* Recall@k: the share of queries whose own object has fewer than ``k`` objects of other groups
  scored strictly above it;
* ROC AUC: the share of (positive, negative) pairs in which the positive scores strictly
  higher (ties count as misses), by the rank-sum (Mann-Whitney) formula.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["MatchingScore", "matching_metrics", "roc_auc"]


@dataclass(frozen=True, eq=False)
class MatchingScore:
    """Matching figures of one descriptor.

    Attributes:
        pos: the similarity of every query to its own object ``(Q,)``.
        neg: the similarities of all negative pairs (flat).
        gap: ``pos.mean() - neg.mean()``.
        recall: Recall@k for each ``k`` asked for.
        auc: ROC AUC of positive against negative pairs.
    """

    pos: NDArray[np.floating]
    neg: NDArray[np.floating]
    gap: float
    recall: dict[int, float]
    auc: float


def roc_auc(pos: ArrayLike, neg: ArrayLike) -> float:
    """ROC AUC of scores ``pos`` (positives) against ``neg`` (negatives): the share of
    (positive, negative) pairs in which the positive scores strictly higher (a tie is a miss);
    NaN when there are no pairs.

    Computed from ranks (the Mann-Whitney U statistic), in ``O((P + N) log(P + N))``.
    """
    p, n = np.asarray(pos).ravel(), np.asarray(neg).ravel()
    if not len(p) or not len(n):
        return float("nan")
    scores = np.concatenate([p, n])
    # stable: a positive tied with negatives ranks below them, so ties count as misses
    ranks = np.argsort(np.argsort(scores, kind="stable"), kind="stable") + 1.0
    return float((ranks[: len(p)].sum() - len(p) * (len(p) + 1) / 2) / (len(p) * len(n)))


def matching_metrics(
    gallery: ArrayLike,
    queries: ArrayLike,
    owner: ArrayLike,
    group: ArrayLike,
    ks: tuple[int, ...] = (1, 5, 10),
) -> MatchingScore:
    """Matching figures of queries against a gallery (see the module's docstring).

    Args:
        gallery: ``(N, D)`` unit descriptors of the objects.
        queries: ``(Q, D)`` unit descriptors of the queries.
        owner: ``(Q,)`` the gallery index of the object each query is a view of.
        group: ``(N,)`` the group (sequence) of each object.
        ks: the ``k`` of the Recall@k figures.
    """
    g, q = np.asarray(gallery), np.asarray(queries)  # their own dtype: float32 stays float32
    own, grp = np.asarray(owner, dtype=np.intp), np.asarray(group)
    sim = q @ g.T  # (queries, objects)
    pos = sim[np.arange(len(q)), own]
    other = grp[None, :] != grp[own][:, None]
    neg = sim[other]
    rank = ((sim > pos[:, None]) & other).sum(axis=1)  # other objects scored above the true one
    recall = {k: float(np.mean(rank < k)) for k in ks}
    gap = float(pos.mean() - neg.mean()) if len(pos) and len(neg) else float("nan")
    return MatchingScore(pos, neg, gap, recall, roc_auc(pos, neg))
