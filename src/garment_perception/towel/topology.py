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
the grasp point or a fold. Every configuration is kept and ranked, and equal scores are
reported as a tie.

Rules rule configurations out and indicators score them
(:mod:`~garment_perception.towel.indicators`: the report's, and five beyond it); beyond the
report too, a chain leaving ``L`` along the diagonal is a fold, not a side
(:attr:`TopologyParameters.side_angle`: a rectangle's sides leave the opposite corner
inclined to the diagonal; a hanging towel's folds run down along it).

The report combines its indicators by hand; here they are summed with the weights of
:class:`TopologyParameters` (set by hand, then checked on the development set of
simulated towels: there the diagonal angle decides the lower side and the others mostly
break ties; varying them changed the result by at most one towel in 55).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from functools import partial

import numpy as np
import shapely

from garment_perception.errors import TowelTopologyError
from garment_perception.towel.arrangement import arrange_layers
from garment_perception.towel.edges import edge_rise
from garment_perception.towel.graph import EdgeGraph
from garment_perception.towel.indicators import (
    _FOLD,
    FOLD,
    LOWER,
    NAMES_AT_GRASP,
    SIDE_AT_GRASP,
    SIDE_AT_LOWEST,
    UPPER,
    _square_at_lowest,
    diagonal_angle_indicator,
    diagonal_layer,
    fold_model_indicator,
    fold_profile_indicator,
    folding_axes,
    hem_axes,
    hidden_sides_at_grasp,
    inclination_indicator,
    known_folds,
    length_indicator,
    lowest_length_indicator,
    opposite_sides,
    outline_indicator,
    parallel_sides_indicator,
    single_side_indicator,
    unmirrored_indicator,
)
from garment_perception.towel.layers import _sides, attach_to_grasp, decompose_layers, walk_side
from garment_perception.towel.synthesis import (
    FOLD_LINE,
    FoldExplanation,
    border_labels,
    explain_by_folds,
    layer_halves,
)

__all__ = [
    "Chain",
    "TopologyParameters",
    "TowelConfiguration",
    "TowelTopology",
    "fold_model_reading",
    "named_halves",
    "rank_configurations",
    "towel_topology",
]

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
    heading : float
        Radians: the image direction of its first stretch, ``atan2(dy, dx)`` away from
        ``start`` (NaN if not measured).
    """

    start: int
    end: int
    edges: tuple
    length: float
    side: str
    angle: float
    outer: bool
    heading: float = float("nan")


@dataclass(frozen=True)
class TopologyParameters:
    """Settings of :func:`towel_topology`.

    Attributes
    ----------
    grasp_radius : float, default 15
        Pixels: junctions this close to the grasp point are the grasp point (twice as
        far when no edge reaches it otherwise: the gripper may hide the corner).
    aim : float, default 25
        Degrees: a free upper end pointing this close to the grasp point is extended to
        it (:func:`~garment_perception.towel.layers.attach_to_grasp`).
    extend_reach : float or None, default 60
        Pixels: only free ends this close to the grasp point are extended (None: any;
        any, too, when no edge would reach the grasp point otherwise).
        An edge that ends farther down has most likely gone behind a fold, not behind
        the gripper: extended, it can make one side run from the lowest point to the
        grasp point, and the long guessed chains it adds at G tie with each other.
        Chosen on the development towels (from the graph: sides at L 35 of 46 for any
        reach from 50 to 150 px, 34 without a limit; from noisy depth 28 against 24,
        with no ties against 15).
    corner_angle : float, default 20
        Degrees: two edges meeting at a smaller turn are one side, not a corner: the
        report joins edges into one only within a direction category, whose tolerance
        is 20 degrees. A looser walk runs on past a neighbouring corner along the fold
        on the silhouette above it. On the development sets (sides at L summed over the
        graph, the graph with labels, exact and noisy depth of seeds 1 and 5: 808
        readings) 45, 35, 30, 25, 20, 15 and 10 gave 269, 290, 299, 306, 310, 310 and
        308 (the layered development set: 46 of 50 at 35, 48 at 20).
    side_angle : float, default 20
        Degrees: a chain that leaves the lowest point closer than this to the diagonal
        is no side of the towel but a fold (unless every chain there does). Hanging by
        a corner, a rectangle's sides leave the opposite corner inclined to the
        diagonal (by at least 26.6 degrees for an aspect of 2 or less), while the folds
        of a hanging towel run down along it: the report's vertical edges, within the
        same 20 degrees as its direction categories
        (:func:`~garment_perception.towel.graph.direction_category`). On the two
        development sets (101 towels, sides at L from the graph / with labels / exact
        / noisy depth) 0 gave 74 / 79 / 60 / 65, 10 gave 76 / 82 / 67 / 70, 20 gave
        76 / 82 / 68 / 71, and 10 to 40 all lie within 5 of these in total.
    layer_corners : {4, 5, 6}, default 5
        The most corners a layer may have
        (:func:`~garment_perception.towel.layers.decompose_layers`: 4, the report's
        triangles and quadrangles; 5 adds the convex pentagon a folded-over corner
        leaves, 6 hexagons). On the development towels 5 found 1 to 4 more layers per
        set and changed no result.
    reach : float, default 30
        Pixels of a chain over which its direction is measured.
    weights : dict
        Indicator name -> weight of the indicator in a configuration's score (and, for
        the names in :data:`~garment_perception.towel.arrangement.WEIGHTS`, in a layer
        arrangement's).
    tie : float, default 1e-9
        Configurations whose scores differ by less are tied.
    max_chains : int, default 5
        Chains at the grasp point beyond the longest this many are folds (the
        configurations grow as 3 to the power of this).
    fold_rise : float, default 0.001
        Metres: the rise of the cloth just inside a chain at G
        (:func:`~garment_perception.towel.edges.edge_rise`) between a hem's and a fold's,
        for :func:`~.indicators.fold_profile_indicator` (read only when
        :func:`towel_topology` is given depth). Chosen, with the indicator's weight of 3,
        on the simulated development towels: see BENCHMARKS.md.
    parallel_tolerance : float, default 3
        Degrees: how closely directions must agree for
        :func:`~.indicators.parallel_sides_indicator` (a right angle at L, a side at G
        running against one at L). On the layered development set (seed 0, from the graph)
        tolerances of 2, 3 and 5 gave 33, 32 and 31 of 50 with every chain at G and L
        named right, against 19 without the indicator; its weight of 2 (1.5 and 3
        gave 32 and 33) lets it outvote the outline indicator, which reads every
        outline chain as a side.
    bend : float, default 0.01
        A chain runs straight, as a flat layer's border does, when it keeps within this
        share of its chord's length from the chord; a chain at G must also be twice
        ``reach`` long (a shorter piece's direction is not known to the parallel
        tolerance). When every chain at G and L runs straight, the outline may show the
        towel flat (:func:`~.indicators.hidden_sides_at_grasp`). On the simulated
        development towels (101, from the graph and from exact and noisy depth), without
        the length, that rule held on two readings from depth, whose chains at G were 36
        to 51 px long; with it, on none. On the layered development sets it held with
        chains at G of 89 px and more. The same condition, with the sides at L at a
        right angle, lets the folds be searched for
        (:func:`~garment_perception.towel.synthesis.explain_by_folds`).
    fold_model_agreement : float, default 0.98
        How well the borders of the best folding of the unfolded towel must agree with
        the edges seen (:func:`~garment_perception.towel.synthesis.border_agreement`,
        within ``fold_model_tolerance``) before its names of the chains at G
        (:func:`~.indicators.fold_model_indicator`, weight 10: it outvotes every other
        indicator) and its halves of the layers are read.
    fold_model_folds : int, default 3
        The most folds through G the search tries (the search grows as ``4^f k^f`` for
        ``k`` chains at G).
    fold_model_budget : int or None, default 50
        The most sequences of fold lines the search folds, each of its two searches
        (:func:`~garment_perception.towel.synthesis.foldings`, the fewest folds first);
        None: every one. It bounds the slowest frames, for a camera loop of 33 ms a
        frame: on the layered development sets (seeds 0 and 10, 250 towels from exact
        and 250 from noisy depth, one core at the machine's usual speed, a 2 px
        tolerance) the slowest frame took 39, 33, 29 and 26 ms with 200, 100, 75 and 50
        sequences; 75 lost one whole configuration of the 500 (and two of 700
        development graphs), 200 none, 30 two. With the 3 px tolerance, 50 instead of
        75 changed one of those 1200 readings (a whole configuration gained) and took
        7 % off the slowest tenth of the development frames (see BENCHMARKS.md).
    fold_model_tolerance : float, optional
        Pixels: how near the edges seen a folding's borders must lie to agree with them
        (:func:`~garment_perception.towel.synthesis.border_agreement`). By default 2 px
        for an edge graph (drawn, or given by a simulator: exact) and 3 px for the edges
        :func:`~garment_perception.towel.analysis.analyse_towel` traces from depth, which
        lie a pixel or two off (the corners' median error is 1.0 px from exact and 1.8 px
        from noisy depth on the layered held-out sets). On the layered development sets
        from depth, 3 px instead of 2 px read 13 more whole configurations of 500 (14
        more and 2 fewer from noisy depth of seed 10, 7 and 4 from its exact depth, 1
        and 3 on seed 0), 2.5 px 9 more; from the graphs it read the same whole
        configurations and took up to 50 times as long on a frame (many more foldings
        pass and tie).
    fold_model : bool, default True
        Whether to search for a folding at all; without it the rules and indicators
        decide alone, as in the report.
    """

    grasp_radius: float = 15.0
    aim: float = 25.0
    extend_reach: float | None = 60.0
    corner_angle: float = 20.0
    side_angle: float = 20.0
    layer_corners: int = 5
    reach: float = 30.0
    weights: dict = field(default_factory=lambda: {
        "diagonal_angle": 1.0, "lowest_length": 0.5, "single_side": 0.5, "inclination": 0.5,
        "unmirrored": 0.5, "outline": 1.0, "length": 0.25, "parallel_sides": 2.0,
        "fold_profile": 3.0, "fold_model": 10.0})
    tie: float = 1e-9
    max_chains: int = 5
    fold_rise: float = 0.001
    parallel_tolerance: float = 3.0
    bend: float = 0.01
    fold_model_agreement: float = 0.98
    fold_model_folds: int = 3
    fold_model_budget: int | None = 50
    fold_model_tolerance: float | None = None
    fold_model: bool = True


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
        Edge id -> one of :data:`~garment_perception.towel.indicators.SIDES` or ``"fold"``
        (edges of the chains at G and L).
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
        Edge ids that are folds: folding axes (shared by two layers) but for the hems
        among them (:func:`~.indicators.hem_axes`), the edges the graph labels as
        folds (:func:`~.indicators.known_folds`), and the chains at G of a flat towel
        whose sides at G are out of view (:func:`~.indicators.hidden_sides_at_grasp`).
    chains_at_grasp, chains_at_lowest : tuple of Chain
    configurations : list of TowelConfiguration
        Best first.
    ties : int
        How many configurations share the best score with the first (0: no tie).
    arrangements : tuple of LayerArrangement
        Where the layers lie on the unfolded towel, best first
        (:func:`~garment_perception.towel.arrangement.arrange_layers`; empty without a
        layer holding the lowest point). They read the best configuration's names of the
        edges (:func:`named_halves`) and do not change them.
    arrangement_ties : int
        How many arrangements share the best score with the first.
    fold_models : tuple of FoldExplanation
        The foldings of the unfolded towel that best show the edges seen, where they
        were searched for and agree well enough to be read
        (:attr:`TopologyParameters.fold_model_agreement`); each one's reading
        (:func:`fold_model_reading`) is a hypothesis the indicators choose among, and
        the layers' halves are what most of them say. Each one's creases on the towel
        laid flat (:meth:`~garment_perception.towel.synthesis.FoldExplanation.creases`)
        are in :meth:`to_dict` as ``creases_px``.
    fold_readings : int
        How many different names the foldings give the chains at G (0 where none was
        read; more than 1: the edges alone do not tell them apart).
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
    arrangements: tuple = ()
    arrangement_ties: int = 0
    fold_models: tuple = ()
    fold_readings: int = 0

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
                "folds": sorted(self.folds),
                "ties": self.ties,
                "configurations": [c.to_dict() for c in self.configurations],
                "arrangement": self.arrangements[0].to_dict() if self.arrangements
                else None,
                "arrangement_ties": self.arrangement_ties,
                "fold_models": [{"folds": len(m.folds), "to_front": list(m.to_front),
                                 "turned": m.turned,
                                 "agreement": round(float(m.agreement), 4),
                                 "creases_px": [np.round(c, 2).tolist()
                                                for c in m.creases()]}
                                for m in self.fold_models],
                "fold_readings": self.fold_readings}


def named_halves(layers: list, configuration: TowelConfiguration, *,
                 unowned: frozenset = frozenset()) -> dict:
    """Return the half of the unfolded towel each layer's named sides put it on.

    The lower side and the side at the grasp point lie on the lower side's half (the
    image side ``configuration.lower_on`` of the diagonal, as the diagonal layer hangs),
    the upper side and the side at the lowest point on the other. A layer holding edges
    named as sides of one half only is on that half: ``{layer index: "left" or
    "right"}`` (layers with no named side, or sides of both halves, are left out).
    Edges in ``unowned`` name no layer's half: a hem of the diagonal layer, as it hangs,
    that a flap behind shares with it (:func:`~.indicators.hem_axes` with
    ``mirrored=False``) belongs to the diagonal layer alone.
    """
    other = _RIGHT if configuration.lower_on == _LEFT else _LEFT
    half_of = {LOWER: configuration.lower_on, SIDE_AT_GRASP: configuration.lower_on,
               UPPER: other, SIDE_AT_LOWEST: other}
    out = {}
    for i, layer in enumerate(layers):
        halves = {half_of.get(configuration.edge_sides.get(e))
                  for e in set(layer.edges) - unowned} - {None}
        if len(halves) == 1:
            out[i] = halves.pop()
    return out


def fold_model_reading(explanation: FoldExplanation, polylines_g) -> dict:
    """Read a folding of the unfolded towel as the names of the chains at G.

    Each chain at G takes the name of the border it lies along
    (:func:`~garment_perception.towel.synthesis.border_labels`): a fold, or a side of
    the rectangle. Which side at G is the upper one depends on which side at L is the
    lower one (the upper side is parallel to it), which the configuration chooses by
    the image side of the diagonal it lies on.

    Parameters
    ----------
    explanation : FoldExplanation
    polylines_g : sequence of ndarray of shape (N, 2)
        Each chain at G's points from G (pixels).

    Returns
    -------
    dict
        ``"left"`` and ``"right"`` (the image side of ``G -> L`` the lower side lies
        on) -> ndarray of shape (k,), int8: each chain's name as an index into
        :data:`~garment_perception.towel.indicators.NAMES_AT_GRASP`, -1 where the
        folding names none or names a side at L.
    """
    G, A, L, _ = explanation.rectangle
    labels = border_labels(explanation, polylines_g)
    diag = L - G
    a_left = diag[0] * (A - G)[1] - diag[1] * (A - G)[0] > 0
    out = {}
    # sides 0 to 3 are G-A, A-L, L-B, B-G: with the lower side A-L, the upper is B-G
    for lower_at_a in (True, False):
        upper, side_at_grasp = (3, 0) if lower_at_a else (0, 3)
        index = {upper: NAMES_AT_GRASP.index(UPPER),
                 side_at_grasp: NAMES_AT_GRASP.index(SIDE_AT_GRASP),
                 FOLD_LINE: NAMES_AT_GRASP.index(FOLD)}
        out[_LEFT if a_left == lower_at_a else _RIGHT] = np.array(
            [index.get(k, -1) for k in labels], dtype=np.int8)
    return out


def _search_folds(g: EdgeGraph, chains_g: tuple, chains_l: tuple, p: TopologyParameters,
                  outline=None, stubs: frozenset = frozenset()) -> tuple:
    """Return the foldings that best show the edges seen, if they agree well enough.

    ``stubs``: edges at G that are no fold line (see :func:`towel_topology`).
    """
    G = g.junction(chains_g[0].start).xy
    L = g.junction(chains_l[0].start).xy
    heads = []
    for c in chains_g:  # measured far out along the first edge (a chain may bend at a
        # junction): the fold lines must be known to a fraction of a pixel
        q = _chain_polyline(g, Chain(c.start, c.end, c.edges[:1], 0.0, c.side, 0.0, False))
        run = np.cumsum(np.r_[0.0, np.hypot(*np.diff(q, axis=0).T)])
        d = q[min(int(np.searchsorted(run, min(3 * p.reach, run[-1]))), len(q) - 1)] - G
        heads.append(float(np.arctan2(d[1], d[0])))
    diag = (L - G) / np.hypot(*(L - G))
    signed = [np.arctan2(diag[0] * np.sin(h) - diag[1] * np.cos(h),
                         diag @ (np.cos(h), np.sin(h))) for h in heads]
    order = np.argsort(signed)
    outer = (heads[order[0]], heads[order[-1]])
    at_g = {e for c in chains_g for e in c.edges[:1]} | stubs
    for e in g.edges:  # a fold line through G hidden near G by a flap in front
        a, b = e.polyline[0], e.polyline[-1]
        far = a if np.hypot(*(a - G)) > np.hypot(*(b - G)) else b
        near = b if far is a else a
        t = (far - near) / max(np.hypot(*(far - near)), 1e-12)
        if e.id not in at_g and e.length >= 10.0 and _runs_straight(
                e.polyline, p.bend) and abs(t[0] * (G - near)[1] - t[1] * (G - near)[0]) < 1.0:
            heads.append(float(np.arctan2(*(far - G)[::-1])))
    side = next(c for c in chains_l if c.outer)
    try:
        return explain_by_folds([shapely.LineString(e.polyline) for e in g.edges], G, L,
                                side.heading, heads, outer=outer,
                                agreement=p.fold_model_agreement,
                                tolerance=2.0 if p.fold_model_tolerance is None
                                else p.fold_model_tolerance,
                                max_folds=p.fold_model_folds, outline=outline,
                                budget=p.fold_model_budget)
    except shapely.errors.GEOSException:  # an overlay GEOS cannot node: no folding is
        return ()  # read, and the rules and indicators decide alone


def _agreed(models: tuple, lines_g: list, polygons: list) -> tuple:
    """Return what the foldings say: ``(readings or None, layer halves or None)``.

    The readings are every folding's (:func:`fold_model_reading`, stacked: for each
    image side of the lower side, an array of shape (m, k)); the indicators choose
    among them. Each tied folding is as likely as the next, so each layer's half is
    the one more than half of them give
    (:func:`~garment_perception.towel.synthesis.layer_halves`); where none has a
    majority, the foldings place it nowhere.
    """
    def majority(values):
        values = list(values)
        best = max(set(values), key=values.count, default=None)
        return best if values.count(best) * 2 > len(values) else -1

    if not models:
        return None, None
    # tied foldings often stack the same layers in the same order (their fold lines or
    # flap orders differ only behind what shows): each such stack is read once, and
    # counts once for each folding that makes it
    keys = [m.rectangle.tobytes() + b"".join(np.ascontiguousarray(xy).tobytes()
                                             + A.tobytes() for xy, A in m.pieces)
            for m in models]
    one = dict(zip(keys, models, strict=True))  # a folding that makes each stack
    read = {k: fold_model_reading(m, lines_g) for k, m in one.items()}
    halves_of = {k: layer_halves(m, polygons) for k, m in one.items()}
    reading = {side: np.array([read[k][side] for k in keys], dtype=np.int8)
               for side in (_LEFT, _RIGHT)}
    each = [halves_of[k] for k in keys]
    halves = {i: majority(e.get(i) for e in each) for i in range(len(polygons))}
    return reading, {i: h for i, h in halves.items() if h not in (-1, None)}


# --- the analysis ----------------------------------------------------------------------

def _chain_polyline(graph: EdgeGraph, chain: Chain) -> np.ndarray:
    """Return a chain's points in order from its start, each edge turned to run on."""
    j, parts = chain.start, []
    for e in chain.edges:
        edge = graph.edge(e)
        forward = edge.junctions[0] == j
        parts.append(edge.polyline if forward else edge.polyline[::-1])
        j = edge.junctions[1] if forward else edge.junctions[0]
    return np.vstack(parts)


def _runs_straight(polyline: np.ndarray, bend: float, length: float = 0.0) -> bool:
    """Whether a polyline keeps within ``bend`` times its chord's length of the chord.

    And whether the chord is at least ``length`` long. O(n) for n points.
    """
    chord = polyline[-1] - polyline[0]
    n = float(np.hypot(*chord))
    if n == 0 or n < length:
        return False
    off = np.abs((polyline[:, 0] - polyline[0, 0]) * chord[1]
                 - (polyline[:, 1] - polyline[0, 1]) * chord[0]) / n
    return bool(off.max() <= bend * n)


def _chains(graph: EdgeGraph, links: dict, start: int, diagonal: np.ndarray,
            grasp_xy: np.ndarray, reach: float, corner_angle: float,
            labelled_folds: frozenset = frozenset(), side_angle: float = 0.0) -> tuple:
    """Return the chains leaving junction ``start`` (G or L).

    ``diagonal`` is the unit vector from G to L. Outermost = the smallest and largest
    signed angle to the diagonal's direction away from ``start``, of the chains without
    an edge in ``labelled_folds`` (a fold is not the towel's outline) and not within
    ``side_angle`` radians of the diagonal unless all are (given at L:
    :attr:`TopologyParameters.side_angle`). At G a chain's side is that of its far end
    seen along G -> L. At L a chain is read as the towel side it
    starts: its side and angle are those of its first stretch, its length that of the
    side walked from L until it turns (:func:`walk_side`), which runs on through the
    junctions where folds touch it. (The angle of the walked side's chord instead was
    worse on the development towels' depth: 28 against 30 of 46.)
    """
    xy0 = graph.junction(start).xy
    at_grasp = np.hypot(*(xy0 - grasp_xy)) < 1e-9
    away = diagonal if at_grasp else -diagonal
    found = []
    for end, edges in links.get(start, {}).items():
        first = graph.edge(edges[0]).polyline
        first = first if np.allclose(first[0], xy0) else first[::-1]
        run = np.cumsum(np.r_[0.0, np.hypot(*np.diff(first, axis=0).T)])
        k = min(int(np.searchsorted(run, min(reach, run[-1]))), len(first) - 1)
        d = first[k] - first[0]
        signed = np.arctan2(away[0] * d[1] - away[1] * d[0], away @ d)
        length = float(sum(graph.edge(e).length for e in edges))
        angle = abs(signed)
        if at_grasp:
            far = graph.junction(end).xy - grasp_xy
        else:
            far = d
            walked = walk_side(graph, start, edges[0], corner_angle=corner_angle,
                               stop_xy=grasp_xy)[2]
            length = float(sum(graph.edge(e).length for e in walked))
        # image x grows to the right and y down: along G -> L, cross > 0 is the left
        cross = diagonal[0] * far[1] - diagonal[1] * far[0]
        found.append((signed, end, tuple(edges), length, _LEFT if cross > 0 else _RIGHT,
                      angle, float(np.arctan2(d[1], d[0]))))
    found.sort()
    hems = [i for i, f in enumerate(found) if not set(f[2]) & labelled_folds]
    inclined = [i for i in hems if found[i][5] >= side_angle]
    hems = inclined or hems  # when every chain runs along the diagonal, the outermost
    outer = {hems[0], hems[-1]} if hems else set()
    return tuple(Chain(start, end, edges, length, side, angle, i in outer, heading)
                 for i, (signed, end, edges, length, side, angle, heading)
                 in enumerate(found))


def rank_configurations(chains_g: tuple, chains_l: tuple, folds: frozenset,
                        params: TopologyParameters, *, apart: tuple = (),
                        rises: np.ndarray | None = None, model: tuple | None = None,
                        keep: int = 20) -> tuple:
    """Enumerate the configurations, apply the rules and score them by the indicators.

    Parameters
    ----------
    chains_g, chains_l : tuple of Chain
        The chains at the grasp point and at the lowest point.
    folds : frozenset of int
        Edges known to be folds (folding axes, labelled so, or shown so by a flat
        towel's outline): a chain holding one is a fold (a rule).
    params : TopologyParameters
    apart : tuple of (int, int)
        Pairs of indices into ``chains_g`` that must not be the same side (they bound
        two layers on opposite halves: :func:`~.indicators.opposite_sides`).
    rises : ndarray of shape (k,), optional
        Each chain at G's rise in metres (:func:`~garment_perception.towel.edges.edge_rise`),
        for :func:`~.indicators.fold_profile_indicator`; without, it is 0.
    model : dict, optional
        The tied foldings' readings (:func:`fold_model_reading`): for each image side of
        the lower side, each folding's name of each chain at G (shape (m, k)), for
        :func:`~.indicators.fold_model_indicator`; without, it is 0.
    keep : int, default 20
        How many of the best configurations to return.

    Returns
    -------
    (list of TowelConfiguration, int)
        The ``keep`` best (stable for equal scores) and how many others share the best
        score (ties).

    Notes
    -----
    ``2 * 3^k`` configurations for ``k`` chains at G that can be sides (at most
    ``max_chains``; the rest are folds), scored at once with NumPy: O(3^k k).
    """
    w = params.weights
    outer_l = [c for c in chains_l if c.outer]
    free = [i for i in sorted(range(len(chains_g)), key=lambda i: -chains_g[i].length)
            if not set(chains_g[i].edges) & folds][:params.max_chains]
    names = np.full((3 ** len(free), len(chains_g)), _FOLD, dtype=np.int8)
    if free:
        names[:, free] = np.array(list(itertools.product(range(3), repeat=len(free))))
    lengths = np.array([c.length for c in chains_g])
    headings = np.array([c.heading for c in chains_g])
    outer = np.array([c.outer for c in chains_g], dtype=bool)
    shared = {"outline": outline_indicator(outer, names),
              "length": length_indicator(lengths, names),
              "fold_profile": np.zeros(len(names)) if rises is None else
              fold_profile_indicator(rises, names, rise=params.fold_rise)}
    scored = []  # (lower_on, lower, other, indicators of shape (n,) each)
    for lower_on in (_LEFT, _RIGHT):
        lower = next((c for c in outer_l if c.side == lower_on), None)
        other = next((c for c in outer_l if c.side != lower_on), None)
        on_lower = np.array([c.side == lower_on for c in chains_g], dtype=bool)
        ind = {"diagonal_angle": diagonal_angle_indicator(lower, other),
               "lowest_length": lowest_length_indicator(lower, other),
               "single_side": single_side_indicator(lower, other),
               "inclination": inclination_indicator(lengths, on_lower, names),
               "unmirrored": unmirrored_indicator(on_lower, names),
               "parallel_sides": parallel_sides_indicator(
                   headings, lower, other, names,
                   tolerance=np.radians(params.parallel_tolerance)),
               "fold_model": 0.0 if model is None else
               fold_model_indicator(names, model[lower_on]),
               **shared}
        ind = {k: np.broadcast_to(np.asarray(v, float), len(names)) for k, v in ind.items()}
        scored.append((lower_on, lower, ind))
    allowed = np.ones(len(names), dtype=bool)
    for a, b in apart:
        allowed &= (names[:, a] != names[:, b]) | (names[:, a] == _FOLD)
    if not allowed.any():  # the rules contradict each other: keep every configuration
        allowed[:] = True
    scores = np.concatenate([np.where(allowed, sum(w.get(k, 0.0) * v
                                                   for k, v in ind.items()), -np.inf)
                             for _, _, ind in scored])
    order = np.argsort(-scores, kind="stable")
    order = order[np.isfinite(scores[order])]
    ties = int(np.sum(scores[order[0]] - scores[order] < params.tie)) - 1
    out = []
    for flat in order[:keep]:
        lower_on, lower, ind = scored[flat // len(names)]
        row = names[flat % len(names)]
        edge_sides = {}
        for c, n in zip(chains_g, row, strict=True):
            for e in c.edges:
                edge_sides[e] = NAMES_AT_GRASP[n]
        for c in chains_l:
            name = (LOWER if c is lower else SIDE_AT_LOWEST) if c.outer else FOLD
            for e in c.edges:
                edge_sides.setdefault(e, name)
        out.append(TowelConfiguration(
            lower_on, {c.end: NAMES_AT_GRASP[n] for c, n in zip(chains_g, row, strict=True)},
            edge_sides, {k: float(v[flat % len(names)]) for k, v in ind.items()},
            float(scores[flat])))
    return out, ties


def towel_topology(graph: EdgeGraph, *, params: TopologyParameters | None = None,
                   depth_m: np.ndarray | None = None, outline=None,
                   keep: int = 20) -> TowelTopology:
    """Read a hanging towel's edge graph as layers placed on the unfolded towel.

    Parameters
    ----------
    graph : EdgeGraph
        Edges and junctions (from the depth front end or given by hand), with the grasp
        pixel set.
    params : TopologyParameters, optional
    depth_m : ndarray of shape (H, W), optional
        Depth in metres, in the graph's pixels: how the cloth bends next to each chain at
        G tells folds from hems (:func:`~.indicators.fold_profile_indicator`).
    outline : shapely.Polygon, optional
        The towel's silhouette, in the graph's pixels (from the depth image's mask):
        what the folding search's folded towel must cover
        (:func:`~garment_perception.towel.synthesis.foldings`). By default the faces
        the edges close.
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
    if not graph.edges:
        raise TowelTopologyError("the edge graph has no edges: no edge of the towel was "
                                 "found to read its layers from")
    from garment_perception.towel.junctions import split_by_direction

    for radius, reach, free in ((p.grasp_radius, p.extend_reach, True),
                                (2 * p.grasp_radius, p.extend_reach, True),
                                (2 * p.grasp_radius, None, True),
                                (2 * p.grasp_radius, None, False)):
        # twice as far, then edges aimed at it from any distance, then from junctions
        # too, when nothing reaches the grasp point: the gripper may hide the corner, so
        # that the towel's edges stop or pass beside it, and a sensor that loses the
        # pixels next to depth jumps can leave the corner's narrow tip out of the mask,
        # where the edges converging at the grasp point meet a little below it
        g = split_by_direction(attach_to_grasp(graph, radius=radius, aim=p.aim,
                                               reach=reach, free_ends=free))
        grasp_xy = np.asarray(g.grasp_pixel, dtype=np.float64)
        grasp = min(g.junctions, key=lambda j: np.hypot(*(j.xy - grasp_xy))).id
        if g.junction(grasp).edges:
            break
    if not g.junction(grasp).edges:
        raise TowelTopologyError("no edge reaches the grasp point: nothing to read "
                                   "the towel's layers from")
    lowest = g.lowest_junction()
    if lowest.id == grasp or lowest.xy[1] <= grasp_xy[1] + p.grasp_radius:
        raise TowelTopologyError("the lowest junction is at the grasp point: the "
                                   "towel does not hang below it")
    layers = decompose_layers(g, corner_angle=p.corner_angle, max_corners=p.layer_corners)
    axes = folding_axes(layers)
    known = known_folds(g)
    links = _sides(g, np.radians(p.corner_angle))
    diag = lowest.xy - g.junction(grasp).xy
    diag = diag / np.hypot(*diag)
    G = g.junction(grasp).xy
    chains_g = _chains(g, links, grasp, diag, G, p.reach, p.corner_angle, known)
    chains_l = _chains(g, links, lowest.id, diag, G, p.reach, p.corner_angle, known,
                       np.radians(p.side_angle))
    # the layers sharing a hem are still neighbours on the unfolded towel (the flap in
    # front and the layer it lies on were folded apart along the fold behind it), but
    # the hem is no fold
    shared_hems = partial(hem_axes, axes, chains_g, chains_l,
                          diagonal=float(np.arctan2(*diag[::-1])),
                          tolerance=np.radians(p.parallel_tolerance))
    # both sides at G folded out of view: every chain at G is a fold
    lines_g = [_chain_polyline(g, c) for c in chains_g]
    straight_l = all(_runs_straight(_chain_polyline(g, c), p.bend)
                     for c in chains_l if c.outer)
    straight_g = [_runs_straight(q, p.bend, 2 * p.reach) for q in lines_g]
    straight = all(straight_g) and straight_l
    hidden = hidden_sides_at_grasp(
        chains_g, chains_l, lowest.xy - G, straight=straight,
        tolerance=np.radians(p.parallel_tolerance),
        hems=frozenset(e.id for e in g.edges if e.kind == "hem"))
    folds = (frozenset(axes) - shared_hems()) | known | hidden
    apart = []
    for a, b in opposite_sides(layers, axes, grasp):
        ca = [i for i, c in enumerate(chains_g) if set(c.edges) & set(layers[a].edges)]
        cb = [i for i, c in enumerate(chains_g) if set(c.edges) & set(layers[b].edges)]
        apart += [(i, k) for i in ca for k in cb if i != k]
    rises = None if depth_m is None else np.array(  # a labelled chain needs no evidence
        [np.nan if all(g.edge(e).kind for e in c.edges) else edge_rise(depth_m, q)
         for c, q in zip(chains_g, lines_g, strict=True)])
    outer_l = [c for c in chains_l if c.outer]
    # near G, edges that leave it at a narrow angle merge in a depth image and part
    # further down: the piece from G is a stub that stops in a free end and is neither
    # of them. It tells nothing of the folds, and the folding search leaves it out.
    stubs = [g.junction(c.end).degree == 1 and np.hypot(*(g.junction(c.end).xy - G))
             < 2 * p.reach for c in chains_g]
    kept = tuple(c for c, stub in zip(chains_g, stubs, strict=True) if not stub)
    stub_edges = frozenset(e for c, stub in zip(chains_g, stubs, strict=True) if stub
                           for e in c.edges)
    flat = (p.fold_model and kept and straight_l and len(outer_l) == 2
            and all(ok for ok, stub in zip(straight_g, stubs, strict=True) if not stub)
            and _square_at_lowest(*outer_l, np.radians(p.parallel_tolerance)))
    models = _search_folds(g, kept, chains_l, p, outline, stub_edges) if flat else ()
    polygons = [layer.polygon(g) for layer in layers]
    reading, model_halves = _agreed(models, lines_g, polygons)
    if reading is not None:  # a folding that shows every edge outranks the rules
        fold = NAMES_AT_GRASP.index(FOLD)  # a fold in every folding, either way
        folds = known | frozenset(
            e for c, a, b in zip(chains_g, reading[_LEFT].T, reading[_RIGHT].T, strict=True)
            if np.all(a == fold) and np.all(b == fold) for e in c.edges)
        apart = []
    configurations, ties = rank_configurations(
        chains_g, chains_l, folds, p, apart=tuple(apart), rises=rises, keep=keep,
        model=reading)
    diagonal = diagonal_layer(layers, lowest.id)
    if model_halves:  # the folding knows which layer holds the diagonal
        held = [i for i, h in model_halves.items() if h == "diagonal"]
        diagonal = diagonal if diagonal in held or not held else held[0]
    arrangements, arrangement_ties = arrange_layers(
        polygons, diagonal, fold_pairs=set(axes.values()),
        apart=opposite_sides(layers, axes, grasp), grasp_xy=G, lowest_xy=lowest.xy,
        named_halves=named_halves(layers, configurations[0],
                                  unowned=shared_hems(mirrored=False))
        if configurations else None,
        model_halves=model_halves,
        unplaced=() if not model_halves else set(range(len(layers))) - set(model_halves),
        weights=p.weights, keep=keep)
    readings = 0 if reading is None else len(
        {(*a, *b) for a, b in zip(reading[_LEFT], reading[_RIGHT], strict=True)})
    return TowelTopology(g, grasp, lowest.id, layers, diagonal, folds, chains_g, chains_l,
                         configurations, ties, arrangements, arrangement_ties, models,
                         readings)

