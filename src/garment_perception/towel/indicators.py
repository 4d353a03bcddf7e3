"""Rules and indicators naming the edges at a hanging towel's corners (report 3.3.2-3.3.3).

The towel hangs from the grasp corner ``G``; its lowest point ``L`` is the opposite corner.
Of the two sides at ``L``, the shorter is the towel's **lower** side and the other its
**side at the lowest point**; at ``G`` the shorter is the **upper** side (parallel to
the lower one) and the other the **side at the grasp point**; any other edge is a
**fold**. :mod:`~garment_perception.towel.topology` enumerates the readings of the edge
chains at ``G`` and ``L`` and ranks them with these functions.

Rules (hard, report 3.3.2):

- :func:`diagonal_layer` -- the layer holding the lowest point holds the diagonal;
- :func:`folding_axes` -- an edge shared by two layers is a fold (the two layers are
  neighbours on the unfolded towel);
- :func:`opposite_sides` -- two layers hanging from the grasp point that are neighbours
  in the hanging towel across a folding axis lie on opposite halves;
- beyond the report, :func:`known_folds` -- an edge the graph labels as a fold is a fold
  (when the graph says; the depth front end does not);
- beyond the report, :func:`hem_axes` -- where the towel shows itself flat, an edge two
  layers share inside the outline that runs against a side at ``L`` is the hem of the
  layer in front, not a fold (the two layers stay neighbours);
- beyond the report, :func:`hidden_sides_at_grasp` -- where the outline alone shows a
  flat rectangle and no chain at ``G`` runs against a side at ``L``, both sides at ``G``
  are folded out of view and every chain at ``G`` is a fold.

Indicators (soft, report 3.3.2-3.3.3, each in [-1, 1]):

- :func:`diagonal_angle_indicator` -- the diagonal makes the larger angle with the lower
  side;
- :func:`lowest_length_indicator` -- the shorter side at ``L`` is the lower side;
- :func:`single_side_indicator` -- with one side visible at ``L``, it is the lower side
  if it makes more than 45 degrees with the diagonal;
- :func:`inclination_indicator` -- the shorter side at ``G`` and the shorter side at
  ``L`` incline the same way;
- :func:`unmirrored_indicator` -- a chain from ``G`` hangs on its own half (it is not
  folded across the diagonal);
- :func:`outline_indicator` -- chains on the outline at ``G`` are sides, chains inside
  it folds (folds usually start near the grasp point);
- :func:`length_indicator` -- the upper side is the shorter one at ``G``;
- beyond the report, :func:`parallel_sides_indicator` -- where the towel shows itself
  hanging as flat layers, a side at ``G`` runs against the opposite side at ``L``
  (directly, or mirrored in a fold through ``G``), and a chain that does not is a fold;
- beyond the report, :func:`fold_profile_indicator` -- with depth, a chain at ``G``
  along which the cloth bends away from the camera just inside it is a fold;
- beyond the report, :func:`fold_model_indicator` -- where a folding of the unfolded
  towel shows every edge seen (:mod:`~garment_perception.towel.synthesis`), each chain
  at ``G`` is what that folding makes it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from garment_perception.towel.graph import EdgeGraph
    from garment_perception.towel.topology import Chain

__all__ = [
    "FOLD",
    "LOWER",
    "NAMES_AT_GRASP",
    "SIDES",
    "SIDE_AT_GRASP",
    "SIDE_AT_LOWEST",
    "UPPER",
    "diagonal_angle_indicator",
    "diagonal_layer",
    "fold_model_indicator",
    "fold_profile_indicator",
    "folding_axes",
    "hem_axes",
    "hidden_sides_at_grasp",
    "inclination_indicator",
    "known_folds",
    "length_indicator",
    "lowest_length_indicator",
    "opposite_sides",
    "outline_indicator",
    "parallel_side_chains",
    "parallel_sides_indicator",
    "single_side_indicator",
    "unmirrored_indicator",
]

UPPER, SIDE_AT_GRASP, LOWER, SIDE_AT_LOWEST = ("upper", "side_at_grasp", "lower",
                                              "side_at_lowest")
SIDES = (UPPER, SIDE_AT_GRASP, LOWER, SIDE_AT_LOWEST)
FOLD = "fold"


# --- rules ---------------------------------------------------------------------------

def diagonal_layer(layers: list, lowest: int) -> int | None:
    """Return the index of the layer holding the diagonal, or None.

    It is the layer whose lowest corner is the towel's lowest point ``lowest`` (report
    3.3.2).
    """
    return next((i for i, layer in enumerate(layers) if layer.lowest == lowest), None)


def folding_axes(layers: list) -> dict:
    """Return the edges shared by two layers: ``{edge id: (layer, layer)}``.

    A whole edge two layers have in common comes from a fold: the two layers are
    neighbours on the unfolded towel and the edge is their folding axis (report 3.3.2).
    O(sum of layer sizes).
    """
    owners: dict = {}
    for i, layer in enumerate(layers):
        for e in set(layer.edges):
            owners.setdefault(e, []).append(i)
    return {e: tuple(o[:2]) for e, o in owners.items() if len(o) >= 2}


def opposite_sides(layers: list, axes: dict, grasp: int) -> list:
    """Return pairs of layers that must lie on opposite halves of the diagonal.

    Two layers that both hang from the grasp point ``grasp`` and share a folding axis
    are neighbours in the hanging towel across that axis; they cannot lie on the same
    half of the unfolded towel (report 3.3.2: otherwise the folded layer would have to
    pass behind the visible part and could not start at the grasp point).
    """
    pairs = []
    for a, b in set(axes.values()):
        if grasp in layers[a].junctions and grasp in layers[b].junctions:
            pairs.append((a, b))
    return sorted(pairs)


def known_folds(graph: EdgeGraph) -> frozenset:
    """Return the ids of the edges the graph itself labels as folds.

    A hand-drawn graph (or the simulator's) may say which edges are folds
    (``kind == "fold"``); such an edge is no side of the towel, so a chain holding one is
    a fold and it is not part of the outline. The depth front end leaves ``kind`` unset:
    then nothing is known and the rules and indicators decide alone.
    """
    return frozenset(e.id for e in graph.edges if e.kind == "fold")


# --- indicators ------------------------------------------------------------------------

def diagonal_angle_indicator(lower: Chain, other: Chain) -> float:
    """+1 if the side read as lower makes the larger angle with the diagonal, else -1.

    For a rectangle hanging by a corner the diagonal makes a larger angle with the short
    (lower) side than with the long one (report 3.3.3, figure 9c); 0 if either side is
    missing.
    """
    if lower is None or other is None:
        return 0.0
    return float(np.sign(lower.angle - other.angle))


def single_side_indicator(lower: Chain | None, other: Chain | None) -> float:
    """Score the one side visible at the lowest point by its angle to the diagonal.

    +1 if it is read as lower and makes more than 45 degrees with the diagonal (or as
    the other side and less), else -1; 0 when both sides or neither are visible.
    """
    seen = [c for c in (lower, other) if c is not None]
    if len(seen) != 1:
        return 0.0
    steep = seen[0].angle > np.pi / 4
    return 1.0 if steep == (seen[0] is lower) else -1.0


def lowest_length_indicator(lower: Chain, other: Chain) -> float:
    """+1 if the side read as lower is the shorter of the two at the lowest point."""
    if lower is None or other is None:
        return 0.0
    return float(np.sign(other.length - lower.length))


# The indicators on the chains at G score many configurations at once: ``names`` is an
# int array of shape (n configurations, k chains) of indices into NAMES_AT_GRASP.
NAMES_AT_GRASP = (UPPER, SIDE_AT_GRASP, FOLD)
_UP, _SIDE, _FOLD = range(3)


def inclination_indicator(lengths: np.ndarray, on_lower_side: np.ndarray,
                          names: np.ndarray) -> np.ndarray:
    """+1 if the shorter side at G and the lower side incline the same way.

    Inclining the same way means lying on opposite image sides of the diagonal (one
    goes down from G, the other up from L). The shorter side at G is the shortest chain
    read as upper; 0 if there is none (report 3.3.3).

    Parameters
    ----------
    lengths : ndarray of shape (k,)
        The chains' lengths.
    on_lower_side : ndarray of shape (k,), bool
        Whether each chain lies on the image side of the diagonal the lower side is on.
    names : ndarray of shape (n, k), int
        Per configuration, each chain's index into :data:`NAMES_AT_GRASP`.

    Returns
    -------
    ndarray of shape (n,)
    """
    up = names == _UP
    if not names.shape[1]:
        return np.zeros(len(names))
    shortest = np.argmin(np.where(up, lengths[None, :], np.inf), axis=1)
    return np.where(up.any(axis=1), np.where(on_lower_side[shortest], -1.0, 1.0), 0.0)


def unmirrored_indicator(on_lower_side: np.ndarray, names: np.ndarray) -> np.ndarray:
    """Score the sides at G by whether they hang on their own half of the diagonal.

    The mean over chains read as sides of +1 for a chain on its own half, -1 for one
    folded across the diagonal (the side at the grasp point shares the lower side's
    half); 0 without sides. Arguments as in :func:`inclination_indicator`.
    """
    named = names != _FOLD
    agree = np.where(on_lower_side[None, :] == (names == _SIDE), 1.0, -1.0)
    n = named.sum(axis=1)
    return np.where(n > 0, (agree * named).sum(axis=1) / np.maximum(n, 1), 0.0)


def outline_indicator(outer: np.ndarray, names: np.ndarray) -> np.ndarray:
    """Score the chains at G by outline: sides on it, folds inside it.

    The mean of +1 for an outline chain read as a side or an inner chain read as a
    fold, -1 otherwise (0 without chains). ``outer``: shape (k,), bool.
    """
    if not names.shape[1]:
        return np.zeros(len(names))
    return np.where(outer[None, :] == (names != _FOLD), 1.0, -1.0).mean(axis=1)


def length_indicator(lengths: np.ndarray, names: np.ndarray) -> np.ndarray:
    """Score the upper side as the shorter one at the grasp point.

    +1 if every chain read as upper is shorter than every one read as the side at the
    grasp point, -1 if every one is longer, else 0 (and 0 without both).
    """
    up, side = names == _UP, names == _SIDE
    ln = lengths[None, :]
    up_max = np.where(up, ln, -np.inf).max(axis=1, initial=-np.inf)
    up_min = np.where(up, ln, np.inf).min(axis=1, initial=np.inf)
    side_max = np.where(side, ln, -np.inf).max(axis=1, initial=-np.inf)
    side_min = np.where(side, ln, np.inf).min(axis=1, initial=np.inf)
    both = up.any(axis=1) & side.any(axis=1)
    return np.where(both, np.where(up_max < side_min, 1.0,
                                   np.where(up_min > side_max, -1.0, 0.0)), 0.0)


def fold_profile_indicator(rises: np.ndarray, names: np.ndarray, *,
                           rise: float) -> np.ndarray:
    """Score the chains at G by how the cloth bends next to them (beyond the report).

    A fold is where the cloth turns over, so just inside it the cloth bends away from the
    camera; a hem ends a sheet that stays flat up to it
    (:func:`~garment_perception.towel.edges.edge_rise`). Each chain's evidence is
    ``tanh((r - rise) / rise)`` for its rise ``r`` (positive: fold-like); it scores that
    if read as a fold and minus that if read as a side, and the indicator is the mean (a
    chain not measured, NaN, scores 0; 0 without chains). It reads the depth the outline
    indicator cannot: that one takes every outline chain at G for a side, and on the
    simulated towels about half of them are folds.

    Parameters
    ----------
    rises : ndarray of shape (k,)
        The chains' rises in metres.
    names : ndarray of shape (n, k), int
        As in :func:`inclination_indicator`.
    rise : float
        Metres: the rise between a hem's and a fold's
        (:attr:`~garment_perception.towel.topology.TopologyParameters.fold_rise`).

    Returns
    -------
    ndarray of shape (n,)

    Notes
    -----
    O(n k).
    """
    if not names.shape[1]:
        return np.zeros(len(names))
    evidence = np.nan_to_num(np.tanh((np.asarray(rises, float) - rise) / rise))
    return np.where(names == _FOLD, evidence[None, :], -evidence[None, :]).mean(axis=1)


def _runs_against(headings: np.ndarray, side: Chain, tolerance: float) -> tuple:
    """Which chains at G run against a side at L: ``(direct (k,), mirrored (k, k))``.

    ``mirrored[i, j]``: chain ``i`` mirrored in chain ``j`` does (never ``i == j``).
    Running against means pointing the opposite way within ``tolerance`` radians (a
    rectangle's opposite sides, walked away from opposite corners). O(k^2).
    """
    def against(heading):
        return np.abs(np.angle(np.exp(1j * (heading - np.pi)))) <= tolerance

    direct = against(headings - side.heading)
    mirrored = against(2 * headings[None, :] - headings[:, None] - side.heading)
    np.fill_diagonal(mirrored, False)
    return direct, mirrored


def _square_at_lowest(lower: Chain | None, other: Chain | None, tolerance: float) -> bool:
    """Whether the two sides at L meet at a right angle (within ``tolerance`` radians)."""
    return lower is not None and other is not None and abs(abs(np.angle(
        np.exp(1j * (lower.heading - other.heading)))) - np.pi / 2) <= tolerance


def parallel_side_chains(headings: np.ndarray, lower: Chain | None, other: Chain | None,
                         *, tolerance: float, mirrored: bool = True) -> np.ndarray:
    """Tell which chains at G the rectangle's parallel sides show to be sides.

    Where the two sides at L meet at a right angle, a chain at G that runs against one
    of them (directly, or mirrored in another chain at G: a flap's turned hem) is a side
    of the towel seen flat (see :func:`parallel_sides_indicator`); nothing is shown
    otherwise. Which side at L is the lower one does not matter here. With
    ``mirrored=False`` only the chains that run directly against one count (sides of
    the diagonal layer, as it hangs).

    Returns
    -------
    ndarray of shape (k,), bool

    Notes
    -----
    O(k^2).
    """
    shown = np.zeros(len(headings), dtype=bool)
    if not _square_at_lowest(lower, other, tolerance):
        return shown
    for side in (lower, other):
        direct, turned = _runs_against(headings, side, tolerance)
        shown |= direct | (mirrored & turned.any(axis=1))
    return shown


def hem_axes(axes: dict, chains_g: tuple, chains_l: tuple, *, diagonal: float,
             tolerance: float, mirrored: bool = True) -> frozenset:
    """Return the folding axes that are hems: edges of chains at G shown to be sides.

    Beyond the report. Two layers seen side by side share an edge where they were folded
    apart, but also where a layer in front ends over the one behind it (a flap folded
    over in front ends at its turned hem; a flap folded behind peeks out past the front
    layer's hem). Where the towel shows itself flat, a chain at G that runs against a
    side at L (:func:`parallel_side_chains`) is such a hem, so its edges are no folding
    axis. On the layered development sets (seeds 0 and 10) 82 of 209 folding axes were
    hems.

    Parameters
    ----------
    axes : dict
        :func:`folding_axes`.
    chains_g, chains_l : tuple of Chain
        The chains at G and at L.
    diagonal : float
        Radians: the image direction from G to L. A chain at G lies inside the outline
        when others leave G on both sides of it (on the outline, a shared edge may be a
        fold that happens to lie along a side: it is kept).
    tolerance : float
        Radians.
    mirrored : bool, default True
        Also the chains that run against a side at L mirrored in another chain at G (a
        flap's turned hems); False: only those that run directly against one (the
        diagonal layer's own sides).

    Returns
    -------
    frozenset of int
        Edge ids.

    Notes
    -----
    O(k^2) for k chains at G.
    """
    outer = [c for c in chains_l if c.outer]
    if len(outer) != 2 or not chains_g:
        return frozenset()
    headings = np.array([c.heading for c in chains_g])
    shown = parallel_side_chains(headings, *outer, tolerance=tolerance, mirrored=mirrored)
    turn = np.angle(np.exp(1j * (headings - diagonal)))
    inside = (turn > turn.min()) & (turn < turn.max())
    return frozenset(e for c, s in zip(chains_g, shown & inside, strict=True) if s
                     for e in c.edges if e in axes)


def hidden_sides_at_grasp(chains_g: tuple, chains_l: tuple, diagonal: np.ndarray, *,
                          straight: bool, tolerance: float, slack: float = 0.02,
                          hems: frozenset = frozenset()) -> frozenset:
    """Return the edges of the chains at G when neither side at G is in view.

    Beyond the report. A towel hanging as flat layers shows its sides at G running
    against the opposite sides at L, directly or mirrored in a fold through G
    (:func:`parallel_side_chains`). Where the outline alone shows the towel as a flat
    rectangle (its two sides at L meet at a right angle, run straight, and are no longer
    than the rectangle's, whose corners are the feet of the perpendiculars from G onto
    them; every chain at G runs straight too) and yet no chain at G runs so, both sides
    at G are folded out of view, behind the towel or under a flap, and every chain at G
    is a fold: the outline there is the line a flap turned over on, which the outline
    indicator would read as a side. On the layered development sets (seeds 0 and 10) it
    held on 24 towels, and 53 of their 62 chains at G were folds; the other 9 were upper
    sides that run against no side at L (turned over more than once), on towels read
    wrong before as well.

    Parameters
    ----------
    chains_g, chains_l : tuple of Chain
        The chains at G and at L.
    diagonal : ndarray of shape (2,)
        The image vector from G to L, in pixels.
    straight : bool
        Whether every chain at G and L runs straight (a flat layer's borders do, a
        sagging cloth's bend).
    tolerance : float
        Radians.
    slack : float, default 0.02
        How much longer than the rectangle's a side at L may be, as a share of the
        diagonal.
    hems : frozenset of int, optional
        Edges the graph labels as hems: a chain at G made of them is a side in view.

    Returns
    -------
    frozenset of int
        Edge ids: every edge of the chains at G, or none.

    Notes
    -----
    O(k^2) for k chains at G.
    """
    outer = [c for c in chains_l if c.outer]
    if not (straight and chains_g and len(outer) == 2
            and _square_at_lowest(*outer, tolerance)):
        return frozenset()
    headings = np.array([c.heading for c in chains_g])
    if parallel_side_chains(headings, *outer, tolerance=tolerance).any() \
            or any(hems.issuperset(c.edges) for c in chains_g):
        return frozenset()
    # the rectangle's corners at the far ends of the sides at L are the feet of the
    # perpendiculars from G (its angles are right): no flat side at L is longer
    rectangle = -np.array([[np.cos(c.heading), np.sin(c.heading)] for c in outer]) @ diagonal
    if (np.array([c.length for c in outer]) > rectangle + slack * np.hypot(*diagonal)).any():
        return frozenset()
    return frozenset(e for c in chains_g for e in c.edges)


def parallel_sides_indicator(headings: np.ndarray, lower: Chain | None,
                             other: Chain | None, names: np.ndarray, *,
                             tolerance: float) -> np.ndarray:
    """Score the chains at G by the rectangle's parallel opposite sides.

    The upper side is parallel to the lower side and the side at the grasp point to the
    side at the lowest point. So where the towel hangs as flat layers (the report's
    "layers of planar polygons"), a side leaving G runs exactly against the opposite
    side leaving L, or, on a flap folded over along a line through G, its mirror image
    in that fold does. The towel shows itself flat so when its two sides at L meet at a
    right angle and some chain at G runs against one of them, directly or mirrored in
    another chain (each within ``tolerance`` radians; a hanging cloth that sags meets
    both only by chance). Then each chain that runs against a side at L (directly, or
    mirrored in a chain read as a fold) scores +1 if read as that side and -1 if not,
    and each other chain read as a side scores -1 (a fold on the outline looks like a
    side otherwise); the indicator is their mean, 0 when the towel is not shown flat or
    no chain scores.

    Parameters
    ----------
    headings : ndarray of shape (k,)
        The chains' image directions away from G (:attr:`Chain.heading`).
    lower, other : Chain or None
        The chains at L read as the lower side and as the side at the lowest point.
    names : ndarray of shape (n, k), int
        As in :func:`inclination_indicator`.
    tolerance : float
        Radians.

    Returns
    -------
    ndarray of shape (n,)

    Notes
    -----
    O(n k^2).
    """
    if not parallel_side_chains(headings, lower, other, tolerance=tolerance).any():
        return np.zeros(len(names))
    folds = names == _FOLD
    runs = np.zeros(names.shape, dtype=bool)  # runs against a side at L
    agrees = np.zeros(names.shape, dtype=bool)  # ... and is read as that side
    for name, side in ((_UP, lower), (_SIDE, other)):
        direct, mirrored = _runs_against(headings, side, tolerance)
        right = direct[None, :] | (folds[:, None, :] & mirrored[None, :, :]).any(axis=2)
        runs |= right
        agrees |= right & (names == name)
    votes = np.where(runs, np.where(agrees, 1.0, -1.0), np.where(folds, 0.0, -1.0))
    n = (runs | ~folds).sum(axis=1)
    return np.where(n > 0, votes.sum(axis=1) / np.maximum(n, 1), 0.0)


def fold_model_indicator(names: np.ndarray, model_names: np.ndarray) -> np.ndarray:
    """Score the chains at G by the names foldings of the unfolded towel give them.

    Where a folding of the rectangle shows every edge seen
    (:func:`~garment_perception.towel.synthesis.explain_by_folds`), each chain at G lies
    along one of its borders: a side of the towel or a fold. For one folding the
    indicator is +1 for the reading that names every chain the folding names as it
    does, -1 for one that names none so, linear between (the mean over the chains the
    folding names). Several foldings can show the same edges equally well: a reading
    scores as well as the folding it agrees with best, and the other indicators choose
    among the foldings' readings.

    Parameters
    ----------
    names : ndarray of shape (n, k), int
        As in :func:`inclination_indicator`.
    model_names : ndarray of shape (k,) or (m, k), int
        Each folding's name of each chain (indices into :data:`NAMES_AT_GRASP`), -1
        where it names none.

    Returns
    -------
    ndarray of shape (n,)
        0 when no folding names a chain.

    Notes
    -----
    O(n k m).

    Examples
    --------
    >>> fold_model_indicator(np.array([[0, 2], [1, 2], [1, 0]]), np.array([0, 2]))
    array([ 1.,  0., -1.])
    >>> fold_model_indicator(np.array([[0, 2], [1, 2], [1, 0]]),
    ...                      np.array([[0, 2], [1, 2]]))
    array([1., 1., 0.])
    """
    out = np.full(len(names), -np.inf)
    for row in np.atleast_2d(model_names):
        named = row >= 0
        if named.any():
            out = np.maximum(out, 2.0 * (names[:, named] == row[named]).mean(axis=1) - 1.0)
    return np.where(np.isfinite(out), out, 0.0)
