"""Where the layers lie on the unfolded towel (report 3.3.2).

The layer holding the lowest point holds the towel's diagonal. Unfolded, the towel is that
layer with the others on its two halves, each half a run of layers outward from the
diagonal layer towards a corner; a layer that hangs on one image side of the diagonal and
is placed on the other half is *mirrored* (folded over to that side). An arrangement
names, for each half (``"left"`` and ``"right"``: the image sides of the diagonal ``G`` ->
``L`` on which a layer of that half hangs unmirrored), its layers from the diagonal
outward. Every arrangement is kept and ranked; rules rule arrangements out, indicators
score them, equal scores are reported as a tie.

Rules (hard):

- :func:`fold_neighbours_rule` -- two layers sharing a folding axis come from one fold and
  are next to each other on the unfolded towel;
- :func:`opposite_halves_rule` -- two such layers that both hang from the grasp point lie
  on different halves (:func:`~garment_perception.towel.indicators.opposite_sides`);
- :func:`convexity_rule` -- the towel is convex: outward from the diagonal, a layer's
  edges are no longer than those of the layer before it on the same half.

Indicators (soft, each in [-1, 1]), on two layers placed next to each other without a
folding axis between them:

- :func:`length_difference_indicator` -- layers joined on the unfolded towel have edges of
  about the same length (their common fold line);
- :func:`neighbour_indicator` -- layers joined on the unfolded towel are usually
  neighbours in the hanging towel (an edge of one lies along part of an edge of the other:
  :func:`hanging_neighbours`);
- neither is read for the pairs :func:`figure8_exception` names (the report's figure 8).

Two indicators break the mirror symmetry (every arrangement has a twin with its halves
swapped): :func:`named_sides_indicator`, a layer holding an edge the best configuration
names as a side of the towel lies on that side's half (beyond the report: it ties the
arrangement to the names of the edges), and the weaker
:func:`unmirrored_layers_indicator`, a layer lies on the half of the image side it hangs
on.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
import shapely

__all__ = [
    "LayerArrangement",
    "arrange_layers",
    "convexity_rule",
    "figure8_exception",
    "fold_neighbours_rule",
    "hanging_neighbours",
    "length_difference_indicator",
    "named_sides_indicator",
    "neighbour_indicator",
    "opposite_halves_rule",
    "unmirrored_layers_indicator",
]

LEFT, RIGHT = "left", "right"


@dataclass(frozen=True)
class LayerArrangement:
    """The layers laid out on the unfolded towel.

    Attributes
    ----------
    diagonal : int
        Index of the layer holding the diagonal.
    left, right : tuple of int
        Layer indices on each half, from the diagonal layer outward.
    mirrored : tuple of int
        The layers placed on the half opposite the image side they hang on.
    indicators : dict
        Indicator name -> its summed value.
    score : float
        Weighted sum of the indicators.
    """

    diagonal: int
    left: tuple
    right: tuple
    mirrored: tuple
    indicators: dict
    score: float

    @property
    def order(self) -> tuple:
        """Every placed layer across the unfolded towel, from the left corner's end."""
        return (*self.left[::-1], self.diagonal, *self.right)

    def joins(self) -> list:
        """Return the pairs of layers placed next to each other, diagonal layer first."""
        out = []
        for half in (self.left, self.right):
            run = (self.diagonal, *half)
            out += list(zip(run[:-1], run[1:], strict=True))
        return out

    def to_dict(self) -> dict:
        """Return the arrangement as plain values (JSON-ready)."""
        return {"diagonal": self.diagonal, "left": list(self.left),
                "right": list(self.right), "mirrored": list(self.mirrored),
                "indicators": {k: round(float(v), 4) for k, v in self.indicators.items()},
                "score": round(float(self.score), 4)}


# --- rules (on many arrangements at once) -------------------------------------------
# An arrangement batch holds every arrangement with the same number of layers on each
# half: ``left`` of shape (n, s) and ``right`` of shape (n, k - s), layer indices from
# the diagonal layer outward.

def _runs(diagonal: int, half: np.ndarray) -> np.ndarray:
    """Return the diagonal layer followed by a half's layers, shape (n, s + 1)."""
    return np.column_stack([np.full(len(half), diagonal), half])


def fold_neighbours_rule(left: np.ndarray, right: np.ndarray, diagonal: int,
                         fold_pairs) -> np.ndarray:
    """Whether each arrangement places every pair sharing a folding axis side by side.

    Returns
    -------
    ndarray of shape (n,), bool
    """
    ok = np.ones(len(left), dtype=bool)
    for a, b in fold_pairs:
        joined = np.zeros(len(left), dtype=bool)
        for run in (_runs(diagonal, left), _runs(diagonal, right)):
            x, y = run[:, :-1], run[:, 1:]
            joined |= (((x == a) & (y == b)) | ((x == b) & (y == a))).any(axis=1)
        ok &= joined
    return ok


def opposite_halves_rule(left: np.ndarray, right: np.ndarray, apart) -> np.ndarray:
    """Whether each arrangement puts the pairs that must be apart on different halves.

    The diagonal layer spans both halves, so a pair holding it always passes.

    Returns
    -------
    ndarray of shape (n,), bool
    """
    ok = np.ones(len(left), dtype=bool)
    for a, b in apart:
        for half in (left, right):
            ok &= ~((half == a).any(axis=1) & (half == b).any(axis=1))
    return ok


def convexity_rule(sizes_outward, *, tolerance: float = 0.1) -> np.ndarray:
    """Whether the layers of a half, from the diagonal outward, do not grow.

    Parameters
    ----------
    sizes_outward : array_like of shape (n, s)
        Per arrangement, the longest edge of each layer of the half, in order.
    tolerance : float
        A layer may be this much (a fraction) longer than the one before it:
        projection and the visible extent blur the lengths.

    Returns
    -------
    ndarray of shape (n,), bool

    Examples
    --------
    >>> convexity_rule([[120.0, 80.0, 60.0], [80.0, 120.0, 60.0]])
    array([ True, False])
    >>> convexity_rule(np.zeros((2, 0)))
    array([ True,  True])
    """
    s = np.asarray(sizes_outward, dtype=np.float64)
    return np.all(s[:, 1:] <= s[:, :-1] * (1.0 + tolerance), axis=1)


# --- indicators -------------------------------------------------------------------------

def _sides(polygon: np.ndarray) -> np.ndarray:
    """Lengths of a closed polygon's sides."""
    return np.hypot(*(np.roll(polygon, -1, axis=0) - polygon).T)


def length_difference_indicator(polygon_a, polygon_b) -> float:
    """Score how well two layers' edges match in length, in [-1, 1].

    Two layers joined by a fold share the fold line, so some edge of one is about as
    long as some edge of the other: 1 minus twice the smallest relative difference
    ``|a - b| / max(a, b)`` over their edge pairs: +1 for an exact match, 0 when the
    closest pair differs by a factor of two.

    Examples
    --------
    >>> tri = np.array([[0, 0], [100, 0], [0, 60]], float)
    >>> big = np.array([[0, 0], [100, 0], [100, 100], [0, 100]], float)
    >>> round(length_difference_indicator(tri, big), 3)
    1.0
    """
    a = _sides(np.asarray(polygon_a, dtype=np.float64))[:, None]
    b = _sides(np.asarray(polygon_b, dtype=np.float64))[None, :]
    rel = np.abs(a - b) / np.maximum(np.maximum(a, b), 1e-12)
    return float(np.clip(1.0 - 2.0 * rel.min(), -1.0, 1.0))


def hanging_neighbours(polygon_a, polygon_b, *, tolerance: float = 3.0,
                       min_overlap: float = 15.0) -> bool:
    """Whether two layers are neighbours in the hanging towel.

    An edge of one lies along part of an edge of the other: at least ``min_overlap``
    pixels of one outline run within ``tolerance`` pixels of the other's. O(n + m) for
    outlines of n and m corners (shapely).
    """
    ring_a = shapely.LinearRing(np.asarray(polygon_a, dtype=np.float64))
    ring_b = shapely.LinearRing(np.asarray(polygon_b, dtype=np.float64))
    return bool(ring_a.intersection(ring_b.buffer(tolerance)).length >= min_overlap)


def neighbour_indicator(polygon_a, polygon_b, **options) -> float:
    """Score +1 if two layers are neighbours in the hanging towel, else -1.

    See :func:`hanging_neighbours` for ``options``.
    """
    return 1.0 if hanging_neighbours(polygon_a, polygon_b, **options) else -1.0


def figure8_exception(a: int, b: int, *, diagonal: int, neighbours, fold_pairs,
                      covers) -> bool:
    """Whether the join of layers ``a`` and ``b`` is one the indicators do not judge.

    The report's figure 8: (1) the diagonal layer and a layer that is its neighbour in
    the hanging towel; (2) a layer joined to the diagonal layer by a folding axis that
    covers it completely, and that layer's own neighbour.

    Parameters
    ----------
    a, b : int
        Layer indices.
    diagonal : int
    neighbours : set of frozenset
        Pairs that are neighbours in the hanging towel.
    fold_pairs : set of frozenset
        Pairs sharing a folding axis.
    covers : set of int
        Layers whose outline holds the diagonal layer's.
    """
    pair = frozenset((a, b))
    if pair not in neighbours:
        return False
    if diagonal in pair:
        return True
    return any(x in covers and frozenset((x, diagonal)) in fold_pairs for x in pair)


def unmirrored_layers_indicator(left: np.ndarray, right: np.ndarray,
                                hangs_left: np.ndarray) -> np.ndarray:
    """Score the layers by whether they lie on the half of the image side they hang on.

    ``hangs_left[i]`` is +1 for a layer hanging on the image left of the diagonal, -1 on
    the right, 0 on it. The mean over the placed layers of +1 on their own half, -1 on
    the other (mirrored); 0 without layers.

    Returns
    -------
    ndarray of shape (n,)
    """
    k = left.shape[1] + right.shape[1]
    if not k:
        return np.zeros(len(left))
    return (hangs_left[left].sum(axis=1) - hangs_left[right].sum(axis=1)) / k


def named_sides_indicator(left: np.ndarray, right: np.ndarray,
                          named_left: np.ndarray) -> np.ndarray:
    """Score the layers by the half their edges' side names put them on.

    On the unfolded towel the lower side and the side at the grasp point lie on one half
    of the diagonal, the upper side and the side at the lowest point on the other
    (:mod:`~garment_perception.towel.topology`), so a layer holding an edge the best
    configuration names as a side belongs to that side's half, mirrored or not.
    ``named_left[i]`` is +1 for a layer so named onto the left half, -1 onto the right,
    0 when its edges name no side (or both halves). As
    :func:`unmirrored_layers_indicator` with these halves in place of the hanging ones.

    Returns
    -------
    ndarray of shape (n,)
    """
    return unmirrored_layers_indicator(left, right, named_left)


def _join_sum(left, right, diagonal, values) -> np.ndarray:
    """Sum a pairwise value (a matrix) over the joins of each arrangement."""
    total = np.zeros(len(left))
    for run in (_runs(diagonal, left), _runs(diagonal, right)):
        total += values[run[:, :-1], run[:, 1:]].sum(axis=1)
    return total


# --- the search ------------------------------------------------------------------------

WEIGHTS = {"length_difference": 1.0, "neighbours": 0.5, "unmirrored_layers": 0.25,
           "named_sides": 1.0, "fold_model": 10.0}


def arrange_layers(polygons, diagonal: int | None, *, fold_pairs=(), apart=(),
                   grasp_xy, lowest_xy, named_halves=None, model_halves=None,
                   unplaced=(), weights: dict | None = None,
                   max_layers: int = 6, keep: int = 20, tie: float = 1e-9) -> tuple:
    """Lay the layers out on the unfolded towel, every arrangement ranked.

    Parameters
    ----------
    polygons : list of ndarray of shape (K, 2)
        Each layer's corners ``(x, y)`` in pixels (:meth:`Layer.polygon`).
    diagonal : int or None
        The layer holding the lowest point; None gives no arrangement.
    fold_pairs : iterable of (int, int)
        Layers sharing a folding axis.
    apart : iterable of (int, int)
        Layers that must lie on different halves.
    grasp_xy, lowest_xy : array_like of shape (2,)
        G and L, for the image side each layer hangs on.
    named_halves : dict, optional
        Layer index -> ``"left"`` or ``"right"``: the half the side names of its edges
        put it on (:func:`named_sides_indicator`).
    model_halves : dict, optional
        Layer index -> ``"left"`` or ``"right"``: the half a folding of the unfolded
        towel that shows every edge puts it on
        (:func:`~garment_perception.towel.synthesis.layer_halves`), scored as
        ``named_halves`` are, under the name ``"fold_model"``. The folding shows how
        the layers lie: with it, the rules are not applied.
    unplaced : iterable of int
        Layers left out of the arrangement (regions the folding shows to be no layer).
    weights : dict, optional
        Indicator name -> weight (default :data:`WEIGHTS`).
    max_layers : int, default 6
        Layers besides the diagonal one beyond the largest this many are left out (the
        arrangements grow as ``(k + 1)!``).
    keep : int, default 20
        How many of the best arrangements to return.
    tie : float
        Scores closer than this to the best are tied with it.

    Returns
    -------
    (tuple of LayerArrangement, int)
        The ``keep`` best arrangements and how many others share the best score. Empty
        (and 0) without a diagonal layer. When the rules rule out every arrangement
        (the layers found contradict each other), every one is kept.

    Notes
    -----
    ``(k + 1)!`` arrangements of ``k`` layers besides the diagonal one, each scored in
    O(k) from the pairwise indicators computed once: O(k^2 + (k + 1)! k).

    Examples
    --------
    A triangle folded down over the upper part of a quadrangle holding the diagonal: the
    two share the folding axis, so the triangle lies next to the diagonal layer.

    >>> quad = np.array([[50, 100], [0, 50], [50, 0], [100, 50]], float)
    >>> tri = np.array([[0, 50], [100, 50], [80, 20]], float)
    >>> best = arrange_layers([quad, tri], 0, fold_pairs=[(0, 1)],
    ...                       grasp_xy=(50, 0), lowest_xy=(50, 100))[0][0]
    >>> best.order, best.mirrored
    ((0, 1), ())
    """
    if diagonal is None or not polygons:
        return (), 0
    w = WEIGHTS if weights is None else {**WEIGHTS, **weights}
    polys = [np.asarray(p, dtype=np.float64) for p in polygons]
    sizes = np.array([_sides(p).max() for p in polys])
    skip = set(unplaced) | {diagonal}
    others = sorted((i for i in range(len(polys)) if i not in skip),
                    key=lambda i: -sizes[i])[:max_layers]
    folds = {frozenset(p) for p in fold_pairs}
    G, L = np.asarray(grasp_xy, dtype=np.float64), np.asarray(lowest_xy, dtype=np.float64)
    axis = (L - G) / max(np.hypot(*(L - G)), 1e-12)
    hangs_on = {}
    for i in others:
        rel = polys[i].mean(axis=0) - G
        cross = axis[0] * rel[1] - axis[1] * rel[0]  # image y down: > 0 is the left
        hangs_on[i] = None if abs(cross) < 2.0 else (LEFT if cross > 0 else RIGHT)
    idx = [diagonal, *others]
    beside = {frozenset((a, b)): neighbour_indicator(polys[a], polys[b])
              for a, b in itertools.combinations(idx, 2)}
    neighbours = {pair for pair, value in beside.items() if value > 0}
    d_shape = shapely.Polygon(polys[diagonal])
    covers = {i for i in others if shapely.Polygon(polys[i]).buffer(2.0).contains(d_shape)}
    n = len(polys)
    lengths, joined = np.zeros((n, n)), np.zeros((n, n))
    for a, b in itertools.combinations(idx, 2):
        pair = frozenset((a, b))
        if pair in folds or figure8_exception(a, b, diagonal=diagonal, neighbours=neighbours,
                                              fold_pairs=folds, covers=covers):
            continue  # a definite join, or one the report leaves alone: 0
        lengths[a, b] = lengths[b, a] = length_difference_indicator(polys[a], polys[b])
        joined[a, b] = joined[b, a] = beside[pair]
    hangs_left, named_left, model_left = np.zeros(n), np.zeros(n), np.zeros(n)
    for i, side in hangs_on.items():
        hangs_left[i] = 0.0 if side is None else (1.0 if side == LEFT else -1.0)
    for halves, out in ((named_halves, named_left), (model_halves, model_left)):
        for i, half in (halves or {}).items():
            out[i] = 1.0 if half == LEFT else -1.0 if half == RIGHT else 0.0
    placed_folds = [tuple(p) for p in folds if p <= set(idx)]
    perms = np.array(list(itertools.permutations(others)), dtype=np.int64).reshape(
        math.factorial(len(others)), len(others))
    batches = []  # (left, right, indicators, allowed) per split
    for split in range(len(others) + 1):
        left, right = perms[:, :split], perms[:, split:]
        ind = {"length_difference": _join_sum(left, right, diagonal, lengths),
               "neighbours": _join_sum(left, right, diagonal, joined),
               "unmirrored_layers": unmirrored_layers_indicator(left, right, hangs_left),
               "named_sides": named_sides_indicator(left, right, named_left),
               "fold_model": named_sides_indicator(left, right, model_left)}
        allowed = np.ones(len(left), dtype=bool) if model_halves else (
            fold_neighbours_rule(left, right, diagonal, placed_folds)
            & opposite_halves_rule(left, right, apart)
            & convexity_rule(sizes[left]) & convexity_rule(sizes[right]))
        batches.append((left, right, ind, allowed))
    allowed = np.concatenate([b[3] for b in batches])
    if not allowed.any():  # the layers found contradict the rules: keep every one
        allowed[:] = True
    scores = np.concatenate([sum(w.get(k, 0.0) * v for k, v in b[2].items())
                             for b in batches])
    scores = np.where(allowed, scores, -np.inf)
    order = np.argsort(-scores, kind="stable")
    order = order[np.isfinite(scores[order])]
    ties = int(np.sum(scores[order[0]] - scores[order] < tie)) - 1
    out = []
    for flat in order[:keep]:
        left, right, ind, _ = batches[flat // len(perms)]
        row = flat % len(perms)
        lt, rt = tuple(int(i) for i in left[row]), tuple(int(i) for i in right[row])
        mirrored = tuple(sorted(i for half, run in ((LEFT, lt), (RIGHT, rt)) for i in run
                                if hangs_on[i] not in (None, half)))
        out.append(LayerArrangement(diagonal, lt, rt, mirrored,
                                    {k: float(v[row]) for k, v in ind.items()},
                                    float(scores[flat])))
    return tuple(out), ties
