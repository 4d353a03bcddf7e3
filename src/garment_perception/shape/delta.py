"""The delta descriptor and partial matching of contours (Riemenschneider et al. 2010).

A fold cuts a garment's outline into fragments, reflects some of them and joins pieces that
were never neighbours, so a folded outline matches its unfolded prototype only in parts.
The delta descriptor of ``n`` points sampled at a fixed spacing is the ``n x n`` matrix of
angles between the chord from each point to every other and the local tangent; a fragment
common to two outlines shows up as equal square blocks on the two matrices' diagonals,
found for every pair of start points and every length at once with summed-area tables.

The angles are signed, so a mirrored fragment has the negated descriptor; a fold reflects
the flap *and* reverses its direction along the outline, so the flap's fragments are found
by matching the reversed query, negated, against the prototype (the report's "second set
of descriptors").

Points are ``(x, y)`` in pixels, origin top-left, y down.

References
----------
.. [1] H. Riemenschneider, M. Donoser and H. Bischof, "Using partial edge contour matches
   for efficient object category localization", ECCV 2010.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from garment_perception.shape._delta_nb import longest_matches_kernel, suppress_kernel

__all__ = ["PartialMatches", "delta_descriptor", "longest_matches", "partial_matches"]

#: Default largest mean angle difference (radians) of a partial match.
DEFAULT_MAX_COST = 0.12
#: Default fewest sample points in a partial match.
DEFAULT_MIN_LENGTH = 10


def delta_descriptor(points, *, step: int = 1) -> np.ndarray:
    """Delta descriptor of a closed, evenly sampled outline.

    Parameters
    ----------
    points : array_like of shape (n, 2)
        Sample points ``(x, y)`` at a fixed spacing along a closed outline, in order.
    step : int, default 1
        The tangent at point ``j`` is the chord ``p[j] - p[j - step]``.

    Returns
    -------
    ndarray of shape (n, n), float64
        ``D[i, j]``: the signed angle in ``(-pi, pi]`` from the tangent at ``j`` to the chord
        ``p[i] - p[j]`` (0 on the diagonal). Invariant to translation, rotation and, for a
        fixed number of samples per unit length, to scale; mirroring the points negates it.

    Raises
    ------
    ValueError
        If ``points`` is not an ``(n, 2)`` array with ``n > step``, or ``step < 1``.

    Notes
    -----
    O(n^2) time and memory.

    Examples
    --------
    >>> sq = np.array([[0, 0], [0, 1], [1, 1], [1, 0]], float)
    >>> np.degrees(delta_descriptor(sq)[2:, 1])  # chords from (0, 1), tangent +y
    array([ -90., -135.])
    >>> mirrored = delta_descriptor(sq * [-1, 1])  # equal to -D up to 2 pi
    >>> np.allclose(np.exp(1j * mirrored), np.exp(-1j * delta_descriptor(sq)))
    True
    """
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ValueError(f"points must have shape (n, 2), got {pts.shape}")
    if not isinstance(step, int | np.integer) or step < 1 or len(pts) <= step:
        raise ValueError(f"step must be an integer in [1, n) with n = {len(pts)}, got {step!r}")
    tangent = pts - np.roll(pts, step, axis=0)
    chord = pts[:, None, :] - pts[None, :, :]  # chord[i, j] = p[i] - p[j]
    cross = tangent[None, :, 0] * chord[..., 1] - tangent[None, :, 1] * chord[..., 0]
    dot = tangent[None, :, 0] * chord[..., 0] + tangent[None, :, 1] * chord[..., 1]
    angles = np.arctan2(cross, dot)
    np.fill_diagonal(angles, 0.0)  # arctan2 of signed zeros would give 0 or pi there
    return angles


def longest_matches(dq, dp, *, max_cost: float = DEFAULT_MAX_COST,
                    max_step_cost: float | None = None,
                    min_length: int = DEFAULT_MIN_LENGTH,
                    max_length: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """For every pair of start points, the longest common fragment of two outlines.

    Parameters
    ----------
    dq, dp : ndarray of shape (n, n) and (m, m)
        Delta descriptors of the query and the prototype (:func:`delta_descriptor`).
    max_cost : float
        Largest mean absolute angle difference (radians) over a fragment's block.
    max_step_cost : float, optional
        Largest mean difference over the row and column each point adds to the block,
        against the ``min_length`` points before it (default ``2 * max_cost``): the
        fragment stops at the first point that does not belong.
    min_length : int
        Fewest points of a fragment.
    max_length : int, optional
        Most points of a fragment; default ``min(n, m) - 1``.

    Returns
    -------
    length : ndarray of shape (n, m), int64
        ``length[a, b]``: the most points ``r`` such that, for every length from
        ``min_length`` to ``r``, that many points of the query from ``a`` on match as many
        points of the prototype from ``b`` on within ``max_cost`` (0: not even
        ``min_length``).
    cost : ndarray of shape (n, m), float64
        The mean angle difference of that fragment (``inf`` where ``length`` is 0).

    Notes
    -----
    O(m (n + L)^2) with summed-area tables, ``L = max_length``; see
    :func:`_longest_matches_reference` for the plain definition.
    """
    dq = np.ascontiguousarray(dq, dtype=np.float64)
    dp = np.ascontiguousarray(dp, dtype=np.float64)
    n, m = len(dq), len(dp)
    limit = min(n, m) - 1
    max_length = limit if max_length is None else int(max_length)
    if not 1 <= min_length <= max_length <= limit:
        raise ValueError(f"need 1 <= min_length <= max_length <= {limit}, got "
                         f"{min_length} and {max_length}")
    length = np.zeros((n, m), np.int64)
    cost = np.full((n, m), np.inf)
    table = np.zeros((n + max_length + 1, n + max_length + 1))
    step = 2.0 * max_cost if max_step_cost is None else float(max_step_cost)
    longest_matches_kernel(dq, dp, float(max_cost), step, int(min_length), max_length,
                           table, length, cost)
    return length, cost


@dataclass(frozen=True, eq=False)
class PartialMatches:
    """Fragments of a query outline matched to a prototype outline.

    Attributes
    ----------
    query_start, prototype_start, length : ndarray of shape (k,), int64
        Fragment ``i`` pairs query points ``query_start[i] + t`` with prototype points
        ``prototype_start[i] + t`` (``t < length[i]``, indices modulo each outline's size),
        or, when ``reversed[i]``, query points ``query_start[i] - t`` (the fragment runs
        backwards along the query: a reflected part).
    cost : ndarray of shape (k,), float64
        Mean angle difference of each fragment, radians.
    affinity : ndarray of shape (k,), float64
        ``(length / n_query) * (1 - cost / max_cost)`` in [0, 1]: long, close fragments
        score high.
    reversed : ndarray of shape (k,), bool
        Whether the fragment was found on the reversed (reflected) query.
    phase : ndarray of shape (k,), int64
        Which of the prototype's samplings the prototype indices refer to.
    n_query, n_prototype : int
        Points of each outline.
    """

    query_start: np.ndarray
    prototype_start: np.ndarray
    length: np.ndarray
    cost: np.ndarray
    affinity: np.ndarray
    reversed: np.ndarray
    phase: np.ndarray
    n_query: int
    n_prototype: int

    def __len__(self) -> int:
        return len(self.length)

    def pairs(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """Index arrays ``(query_indices, prototype_indices)`` of fragment ``i``."""
        t = np.arange(self.length[i])
        sign = -1 if self.reversed[i] else 1
        return ((self.query_start[i] + sign * t) % self.n_query,
                (self.prototype_start[i] + t) % self.n_prototype)


def partial_matches(query, prototype, *, max_cost: float = DEFAULT_MAX_COST,
                    max_step_cost: float | None = None,
                    min_length: int = DEFAULT_MIN_LENGTH, max_length: int | None = None,
                    reflected: bool = True, overlap: float = 0.5,
                    max_matches: int = 300) -> PartialMatches:
    """Match fragments of a query outline to a prototype, as they are and reflected.

    Parameters
    ----------
    query : array_like of shape (n, 2)
        Closed outline sampled at a fixed spacing, counter-clockwise on screen.
    prototype : array_like of shape (m, 2) or (P, m, 2)
        The prototype sampled at the same spacing; or ``P`` samplings of it shifted along
        the outline by fractions of the spacing (phases). Two outlines sampled from
        different start points disagree by up to half a spacing, which costs the
        descriptor of a true fragment as much as a wrong fragment a few points long;
        each start pair keeps its best phase.
    max_cost, max_step_cost, min_length, max_length
        As in :func:`longest_matches`.
    reflected : bool, default True
        Also match the reversed, mirrored query (fragments of a folded-over part).
    overlap : float, default 0.5
        A fragment is dropped when a better one of the same orientation covers more than
        this fraction of it on both outlines (the same stretch found from a neighbouring
        start or shifted by a point).
    max_matches : int, default 300
        Most fragments returned, best affinity first.

    Returns
    -------
    PartialMatches
        Best affinity first; empty when nothing matches.

    Notes
    -----
    O(P m (n + L)^2) per orientation for :func:`longest_matches`, then O(k M L) for the
    suppression of the ``k`` maximal fragments (``M = max_matches``).

    Examples
    --------
    >>> t = np.linspace(0, 2 * np.pi, 60, endpoint=False)
    >>> blob = np.column_stack([np.cos(t) * (3 + np.cos(3 * t)), np.sin(t) * 3])
    >>> pm = partial_matches(blob[10:] @ [[0, 1], [-1, 0]], blob, max_length=40,
    ...                      reflected=False)
    >>> int(pm.length[0]), float(pm.cost[0]) < 1e-9
    (40, True)
    """
    q = np.asarray(query, dtype=np.float64)
    phased = np.asarray(prototype, dtype=np.float64)
    if phased.ndim == 2:
        phased = phased[None]
    if q.ndim != 2 or q.shape[1] != 2 or phased.ndim != 3 or phased.shape[2] != 2:
        raise ValueError(f"query must be (n, 2) and prototype (m, 2) or (P, m, 2); got "
                         f"{q.shape} and {np.shape(prototype)}")
    dps = [delta_descriptor(p) for p in phased]
    found = []
    for rev in (False, True) if reflected else (False,):
        dq = -delta_descriptor(q[::-1]) if rev else delta_descriptor(q)
        length = cost = phase = None
        for k, dp in enumerate(dps):
            lk, ck = longest_matches(dq, dp, max_cost=max_cost, max_step_cost=max_step_cost,
                                     min_length=min_length, max_length=max_length)
            if length is None:
                length, cost, phase = lk, ck, np.zeros(lk.shape, np.int64)
                continue
            better = (lk > length) | ((lk == length) & (ck < cost))
            length, cost = np.where(better, lk, length), np.where(better, ck, cost)
            phase = np.where(better, k, phase)
        # keep only maximal fragments: not the tail of the one starting a point earlier
        inner = np.roll(np.roll(length, 1, axis=0), 1, axis=1) >= length + 1
        a, b = np.nonzero((length > 0) & ~inner)
        qa = (len(q) - 1 - a) if rev else a  # the reversed query's point a, in query order
        found.append((qa, b, length[a, b], cost[a, b], np.full(len(a), rev), phase[a, b]))
    qa, b, r, c, rev, ph = (np.concatenate(x) for x in zip(*found, strict=True))
    affinity = (r / len(q)) * (1.0 - c / max_cost)
    order = np.argsort(-affinity, kind="stable")
    keep = _suppress(qa[order], b[order], r[order], rev[order], len(q), phased.shape[1],
                     overlap, max_matches)
    sel = order[keep]
    return PartialMatches(qa[sel], b[sel], r[sel], c[sel], affinity[sel], rev[sel], ph[sel],
                          len(q), phased.shape[1])


def _suppress(qa, b, r, rev, n, m, overlap, limit) -> np.ndarray:
    """Greedy suppression of fragments that repeat a better one on both outlines.

    Fragment ``i`` repeats a kept ``j`` of the same orientation when more than ``overlap``
    of its points lie in ``j``'s stretch of the query and of the prototype; O(k limit L).
    """
    keep = np.zeros(len(r), bool)
    suppress_kernel(np.ascontiguousarray(qa, np.int64), np.ascontiguousarray(b, np.int64),
                    np.ascontiguousarray(r, np.int64), np.ascontiguousarray(rev, np.bool_),
                    int(n), int(m), float(overlap), int(limit), keep)
    return np.nonzero(keep)[0]


def _suppress_reference(qa, b, r, rev, n, m, overlap, limit) -> np.ndarray:
    """Plain NumPy definition of :func:`_suppress` (for tests)."""
    kept: list[int] = []
    for i in range(len(r)):
        if len(kept) >= limit:
            break
        t = np.arange(r[i])
        qi = set(((qa[i] - t) % n if rev[i] else (qa[i] + t) % n).tolist())
        pi = set(((b[i] + t) % m).tolist())
        if any(rev[j] == rev[i]
               and len(qi & set(((qa[j] - np.arange(r[j])) % n if rev[j]
                                 else (qa[j] + np.arange(r[j])) % n).tolist())) > overlap * r[i]
               and len(pi & set(((b[j] + np.arange(r[j])) % m).tolist())) > overlap * r[i]
               for j in kept):
            continue
        kept.append(i)
    return np.array(kept, dtype=np.int64)


def _longest_matches_reference(dq, dp, max_cost, max_step_cost, min_length, max_length):
    """Plain NumPy definition of :func:`longest_matches` (for tests); O(n m L^3)."""
    n, m = len(dq), len(dp)
    length = np.zeros((n, m), np.int64)
    cost = np.full((n, m), np.inf)
    for a in range(n):
        for b in range(m):
            for r in range(min_length, max_length + 1):
                ia, ib = (a + np.arange(r)) % n, (b + np.arange(r)) % m
                d = np.abs(dq[np.ix_(ia, ia)] - dp[np.ix_(ib, ib)])
                d = np.minimum(d, 2 * np.pi - d)
                w = min_length
                step = (d[-1, -w:].sum() + d[-w:, -1].sum() - d[-1, -1]) / (2 * w - 1)
                if d.mean() > max_cost or (r > min_length and step > max_step_cost):
                    break
                length[a, b], cost[a, b] = r, d.mean()
    return length, cost
