"""Where the visible parts of a hanging towel lie on the unfolded towel (report 3.3).

The towel hangs from the grasp corner ``G``; its lowest point ``L`` is the opposite
corner, so the line from ``G`` to ``L`` is the towel's diagonal. Of the two sides at
``L``, the shorter is the towel's **lower** side and the other its **side at the
lowest point**; at ``G`` the shorter side is the **upper** side (parallel to the lower
one) and the other the **side at the grasp point**. In the unfolded towel the lower
side and the side at the grasp point lie on one half of the diagonal, the upper side and
the side at the lowest point on the other.

A configuration chooses the image side of the diagonal on which the lower side lies and,
for every edge chain leaving the grasp point, whether it is the upper side, the side at
the grasp point or a fold. Rules rule configurations out; indicators score them; every
configuration is kept and ranked, and equal scores are reported as a tie.

Rules (hard, report 3.3.2):

- :func:`diagonal_layer` -- the layer holding the lowest point holds the diagonal;
- :func:`folding_axes` -- an edge shared by two layers is a fold (the two layers are
  neighbours on the unfolded towel);
- :func:`opposite_sides` -- two layers hanging from the grasp point that are neighbours
  in the hanging towel across a folding axis lie on opposite halves.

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
- :func:`length_indicator` -- the upper side is the shorter one at ``G``.

The indicator weights of :class:`TopologyParameters` were chosen on simulated training
towels (see BENCHMARKS.md); the report combines its indicators by hand.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np

from garment_perception.errors import TowelTopologyError
from garment_perception.towel.graph import EdgeGraph
from garment_perception.towel.layers import _sides, attach_to_grasp, decompose_layers

__all__ = [
    "FOLD",
    "LOWER",
    "SIDE_AT_GRASP",
    "SIDE_AT_LOWEST",
    "SIDES",
    "UPPER",
    "Chain",
    "TopologyParameters",
    "TowelConfiguration",
    "TowelTopology",
    "diagonal_angle_indicator",
    "diagonal_layer",
    "folding_axes",
    "inclination_indicator",
    "length_indicator",
    "lowest_length_indicator",
    "opposite_sides",
    "outline_indicator",
    "rank_configurations",
    "single_side_indicator",
    "towel_topology",
    "unmirrored_indicator",
]

UPPER, SIDE_AT_GRASP, LOWER, SIDE_AT_LOWEST = ("upper", "side_at_grasp", "lower",
                                              "side_at_lowest")
SIDES = (UPPER, SIDE_AT_GRASP, LOWER, SIDE_AT_LOWEST)
FOLD = "fold"
_LEFT, _RIGHT = "left", "right"


@dataclass(frozen=True)
class Chain:
    """A corner-to-corner run of edges leaving the grasp point or the lowest point.

    Attributes
    ----------
    start, end : int
        Junction ids (``start`` is G or L).
    edges : tuple of int
        The edges along it, from ``start``.
    length : float
        Pixels.
    side : str
        ``"left"`` or ``"right"``: the image side of the diagonal its far end lies on.
    angle : float
        Radians between the diagonal (pointing away from ``start``) and the chain's
        first stretch.
    outer : bool
        Whether it is one of the two outermost chains at ``start`` (on the outline).
    """

    start: int
    end: int
    edges: tuple
    length: float
    side: str
    angle: float
    outer: bool


@dataclass(frozen=True)
class TopologyParameters:
    """Settings of :func:`towel_topology`.

    Attributes
    ----------
    grasp_radius : float, default 15
        Pixels: junctions this close to the grasp point are the grasp point.
    corner_angle : float, default 35
        Degrees: two edges meeting at a smaller turn are one side, not a corner.
    reach : float, default 30
        Pixels of a chain over which its direction is measured.
    weights : dict
        Indicator name -> weight of the indicator in a configuration's score.
    tie : float, default 1e-9
        Configurations whose scores differ by less are tied.
    max_chains : int, default 5
        Chains at the grasp point beyond the longest this many are folds (the
        configurations grow as 3 to the power of this).
    """

    grasp_radius: float = 15.0
    corner_angle: float = 35.0
    reach: float = 30.0
    weights: dict = field(default_factory=lambda: {
        "diagonal_angle": 1.0, "lowest_length": 0.5, "single_side": 0.5, "inclination": 0.5,
        "unmirrored": 0.5, "outline": 1.0, "length": 0.25})
    tie: float = 1e-9
    max_chains: int = 5


@dataclass(frozen=True)
class TowelConfiguration:
    """One reading of the hanging towel.

    Attributes
    ----------
    lower_on : str
        ``"left"`` or ``"right"``: the image side of the diagonal the lower side is on.
    chain_sides : dict
        End junction of each chain at G -> ``"upper"``, ``"side_at_grasp"`` or
        ``"fold"``; the chains at L are named by ``lower_on``.
    edge_sides : dict
        Edge id -> one of :data:`SIDES` or ``"fold"`` (edges of the chains at G and L).
    indicators : dict
        Indicator name -> value in [-1, 1].
    score : float
        The weighted sum of the indicators.
    """

    lower_on: str
    chain_sides: dict
    edge_sides: dict
    indicators: dict
    score: float

    def to_dict(self) -> dict:
        """Return the configuration as plain values (JSON-ready)."""
        return {"lower_on": self.lower_on,
                "edge_sides": {str(k): v for k, v in sorted(self.edge_sides.items())},
                "indicators": {k: round(float(v), 4) for k, v in self.indicators.items()},
                "score": round(float(self.score), 4)}


@dataclass(frozen=True)
class TowelTopology:
    """What :func:`towel_topology` found.

    Attributes
    ----------
    graph : EdgeGraph
        The graph attached to the grasp point and split by direction.
    grasp, lowest : int
        Junction ids of G and L.
    layers : list of Layer
    diagonal : int or None
        Index in ``layers`` of the layer holding the diagonal.
    folds : frozenset of int
        Edge ids that are folding axes (shared by two layers).
    chains_at_grasp, chains_at_lowest : tuple of Chain
    configurations : list of TowelConfiguration
        Best first.
    ties : int
        How many configurations share the best score with the first (0: no tie).
    """

    graph: EdgeGraph
    grasp: int
    lowest: int
    layers: list
    diagonal: int | None
    folds: frozenset
    chains_at_grasp: tuple
    chains_at_lowest: tuple
    configurations: list
    ties: int

    @property
    def best(self) -> TowelConfiguration:
        """The best-ranked configuration."""
        return self.configurations[0]

    def to_dict(self) -> dict:
        """Return the topology as plain values (JSON-ready)."""
        xy = {j.id: j.xy for j in self.graph.junctions}
        return {"grasp_xy": np.round(xy[self.grasp], 2).tolist(),
                "lowest_xy": np.round(xy[self.lowest], 2).tolist(),
                "layers": [layer.to_dict() for layer in self.layers],
                "diagonal_layer": self.diagonal,
                "folding_axes": sorted(self.folds),
                "ties": self.ties,
                "configurations": [c.to_dict() for c in self.configurations]}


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


def inclination_indicator(upper: Chain | None, lower_on: str) -> float:
    """+1 if the shorter side at G and the lower side incline the same way.

    Inclining the same way means lying on opposite image sides of the diagonal (one
    goes down from G, the other up from L). ``upper`` is the shortest chain read as the
    upper side; 0 if there is none (report 3.3.3).
    """
    if upper is None:
        return 0.0
    return 1.0 if upper.side != lower_on else -1.0


def unmirrored_indicator(chains: tuple, names: tuple, lower_on: str) -> float:
    """Score the sides at G by whether they hang on their own half of the diagonal.

    The mean of +1 for a chain on its own half, -1 for one folded across the diagonal
    (the side at the grasp point shares the lower side's half).
    """
    votes = [(1.0 if (c.side == lower_on) == (n == SIDE_AT_GRASP) else -1.0)
             for c, n in zip(chains, names, strict=True) if n != FOLD]
    return float(np.mean(votes)) if votes else 0.0


def outline_indicator(chains: tuple, names: tuple) -> float:
    """Score the chains at G by outline: sides on it, folds inside it.

    The mean of +1 for an outline chain read as a side or an inner chain read as a
    fold, -1 otherwise.
    """
    if not chains:
        return 0.0
    return float(np.mean([1.0 if c.outer == (n != FOLD) else -1.0
                          for c, n in zip(chains, names, strict=True)]))


def length_indicator(chains: tuple, names: tuple) -> float:
    """Score the upper side as the shorter one at the grasp point.

    +1 if every chain read as upper is shorter than every one read as the side at the
    grasp point, -1 if longer, 0 without both.
    """
    up = [c.length for c, n in zip(chains, names, strict=True) if n == UPPER]
    side = [c.length for c, n in zip(chains, names, strict=True) if n == SIDE_AT_GRASP]
    if not up or not side:
        return 0.0
    return 1.0 if max(up) < min(side) else (-1.0 if min(up) > max(side) else 0.0)


# --- the analysis ----------------------------------------------------------------------

def _chains(graph: EdgeGraph, links: dict, start: int, diagonal: np.ndarray,
            grasp_xy: np.ndarray, reach: float) -> tuple:
    """Return the chains leaving junction ``start``.

    ``diagonal`` is the unit vector from G to L. Outermost = the smallest and largest
    signed angle to the diagonal's direction away from ``start``; a chain's side is that
    of its far end seen along G -> L.
    """
    xy0 = graph.junction(start).xy
    away = diagonal if np.hypot(*(xy0 - grasp_xy)) < 1e-9 else -diagonal
    found = []
    for end, edges in links.get(start, {}).items():
        pts = [graph.edge(e).polyline for e in edges]
        first = pts[0] if np.allclose(pts[0][0], xy0) else pts[0][::-1]
        run = np.cumsum(np.r_[0.0, np.hypot(*np.diff(first, axis=0).T)])
        k = min(int(np.searchsorted(run, min(reach, run[-1]))), len(first) - 1)
        d = first[k] - first[0]
        signed = np.arctan2(away[0] * d[1] - away[1] * d[0], away @ d)
        far = graph.junction(end).xy - grasp_xy
        # image x grows to the right and y down: along G -> L, cross > 0 is the left
        cross = diagonal[0] * far[1] - diagonal[1] * far[0]
        length = float(sum(graph.edge(e).length for e in edges))
        found.append((signed, end, tuple(edges), length, _LEFT if cross > 0 else _RIGHT))
    found.sort()
    return tuple(Chain(start, end, edges, length, side, abs(signed),
                       i in (0, len(found) - 1))
                 for i, (signed, end, edges, length, side) in enumerate(found))


def rank_configurations(chains_g: tuple, chains_l: tuple, folds: frozenset,
                        params: TopologyParameters) -> list:
    """Enumerate the configurations, apply the rules and score them by the indicators.

    Parameters
    ----------
    chains_g, chains_l : tuple of Chain
        The chains at the grasp point and at the lowest point.
    folds : frozenset of int
        Edges known to be folding axes (they make a chain a fold).
    params : TopologyParameters

    Returns
    -------
    list of TowelConfiguration
        Best first (stable for equal scores).

    Notes
    -----
    O(2 * 3^k) configurations for ``k`` chains at G that can be sides (at most
    ``max_chains``; the rest are folds).
    """
    w = params.weights
    outer_l = [c for c in chains_l if c.outer]
    free = sorted((c for c in chains_g if not set(c.edges) & folds),
                  key=lambda c: -c.length)[:params.max_chains]
    free_ids = {c.end for c in free}
    configurations = []
    for lower_on in (_LEFT, _RIGHT):
        lower = next((c for c in outer_l if c.side == lower_on), None)
        other = next((c for c in outer_l if c.side != lower_on), None)
        if lower is other:
            other = None
        for names_free in itertools.product((UPPER, SIDE_AT_GRASP, FOLD), repeat=len(free)):
            chosen = dict(zip((c.end for c in free), names_free, strict=True))
            names = tuple(chosen.get(c.end, FOLD) for c in chains_g)
            uppers = [c for c, n in zip(chains_g, names, strict=True) if n == UPPER]
            ind = {
                "diagonal_angle": diagonal_angle_indicator(lower, other),
                "lowest_length": lowest_length_indicator(lower, other),
                "single_side": single_side_indicator(lower, other),
                "inclination": inclination_indicator(
                    min(uppers, key=lambda c: c.length) if uppers else None, lower_on),
                "unmirrored": unmirrored_indicator(chains_g, names, lower_on),
                "outline": outline_indicator(chains_g, names),
                "length": length_indicator(chains_g, names),
            }
            score = float(sum(w.get(k, 0.0) * v for k, v in ind.items()))
            edge_sides = {}
            for c, n in zip(chains_g, names, strict=True):
                for e in c.edges:
                    edge_sides[e] = n
            for c in chains_l:
                name = (LOWER if c is lower else SIDE_AT_LOWEST) if c.outer else FOLD
                for e in c.edges:
                    edge_sides.setdefault(e, name)
            configurations.append(TowelConfiguration(
                lower_on, {c.end: n for c, n in zip(chains_g, names, strict=True)
                           if c.end in free_ids or n != FOLD},
                edge_sides, ind, score))
    configurations.sort(key=lambda c: -c.score)
    return configurations


def towel_topology(graph: EdgeGraph, *, params: TopologyParameters | None = None,
                   keep: int = 20) -> TowelTopology:
    """Read a hanging towel's edge graph as layers placed on the unfolded towel.

    Parameters
    ----------
    graph : EdgeGraph
        Edges and junctions (from the depth front end or given by hand), with the grasp
        pixel set.
    params : TopologyParameters, optional
    keep : int, default 20
        Configurations kept in the answer (best first).

    Returns
    -------
    TowelTopology

    Raises
    ------
    TowelTopologyError
        If the graph has no grasp pixel, no edge at the grasp point, or its lowest point
        is the grasp point (nothing hangs below it).

    Examples
    --------
    A towel hanging flat from its top corner, the lower side on the image left:

    >>> from garment_perception.towel.junctions import _graph_from_polylines
    >>> G, N1, L, N2 = [100, 0], [40, 60], [110, 200], [200, 150]
    >>> sides = [[G, N1], [N1, L], [L, N2], [N2, G]]
    >>> g = _graph_from_polylines([np.array(s, float) for s in sides], 2.0, G)
    >>> t = towel_topology(g)
    >>> t.best.lower_on, sorted(t.best.edge_sides.values())
    ('right', ['lower', 'side_at_grasp', 'side_at_lowest', 'upper'])
    """
    p = params or TopologyParameters()
    if graph.grasp_pixel is None:
        raise TowelTopologyError("the edge graph has no grasp pixel")
    from garment_perception.towel.junctions import split_by_direction

    g = split_by_direction(attach_to_grasp(graph, radius=p.grasp_radius))
    grasp_xy = np.asarray(g.grasp_pixel, dtype=np.float64)
    grasp = min(g.junctions, key=lambda j: np.hypot(*(j.xy - grasp_xy))).id
    if not g.junction(grasp).edges:
        raise TowelTopologyError("no edge reaches the grasp point: nothing to read "
                                   "the towel's layers from")
    lowest = g.lowest_junction()
    if lowest.id == grasp or lowest.xy[1] <= grasp_xy[1] + p.grasp_radius:
        raise TowelTopologyError("the lowest junction is at the grasp point: the "
                                   "towel does not hang below it")
    layers = decompose_layers(g, corner_angle=p.corner_angle)
    axes = folding_axes(layers)
    folds = frozenset(axes)
    links = _sides(g, np.radians(p.corner_angle))
    diag = lowest.xy - g.junction(grasp).xy
    diag = diag / np.hypot(*diag)
    G = g.junction(grasp).xy
    chains_g = _chains(g, links, grasp, diag, G, p.reach)
    chains_l = _chains(g, links, lowest.id, diag, G, p.reach)
    configurations = rank_configurations(chains_g, chains_l, folds, p)
    if not configurations:
        raise TowelTopologyError("no configuration of the towel fits its edges")
    best = configurations[0].score
    ties = sum(1 for c in configurations[1:] if best - c.score < p.tie)
    return TowelTopology(g, grasp, lowest.id, layers, diagonal_layer(layers, lowest.id),
                         folds, chains_g, chains_l, configurations[:keep], ties)

