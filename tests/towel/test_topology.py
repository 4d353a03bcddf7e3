import numpy as np
import pytest

from garment_perception.bench.towel import (
    _TruthLabels,
    score_arrangement,
    score_topology,
    side_names,
    without_kinds,
)
from garment_perception.errors import TowelTopologyError
from garment_perception.sim.layered import layered_towel
from garment_perception.towel import topology as topology_module
from garment_perception.towel.graph import EdgeGraph, Junction, TowelEdge
from garment_perception.towel.indicators import (
    FOLD,
    LOWER,
    SIDE_AT_GRASP,
    SIDE_AT_LOWEST,
    UPPER,
    folding_axes,
)
from garment_perception.towel.junctions import _graph_from_polylines
from garment_perception.towel.layers import Layer
from garment_perception.towel.topology import (
    Chain,
    TopologyParameters,
    TowelConfiguration,
    _chain_polyline,
    named_halves,
    towel_topology,
)


def _towel(G, N1, L, N2, *extra):
    sides = [[G, N1], [N1, L], [L, N2], [N2, G], *extra]
    return _graph_from_polylines([np.array(s, float) for s in sides], 2.0, G)


def _names(topology):
    """Side name of each drawn side, keyed by its end points."""
    g = topology.graph
    out = {}
    for e, name in topology.best.edge_sides.items():
        a, b = (tuple(np.round(p).astype(int)) for p in g.edge(e).ends)
        out[frozenset((a, b))] = name
    return out


@pytest.mark.parametrize("mirror", [False, True])
def test_a_flat_towel_names_its_four_sides(mirror):
    # G at the top; the short sides (85 and 103 px) are G-N1 and L-N2
    G, N1, L, N2 = [100, 0], [40, 60], [110, 200], [200, 150]
    if mirror:  # the same towel seen from its back: left and right swap
        G, N1, L, N2 = ([300 - x, y] for x, y in (G, N1, L, N2))
    t = towel_topology(_towel(G, N1, L, N2))
    names = _names(t)
    key = lambda a, b: frozenset((tuple(a), tuple(b)))  # noqa: E731
    assert names[key(G, N1)] == UPPER and names[key(N2, G)] == SIDE_AT_GRASP
    assert names[key(L, N2)] == LOWER and names[key(N1, L)] == SIDE_AT_LOWEST
    assert t.best.lower_on == ("left" if mirror else "right")
    assert t.ties == 0


def test_the_lower_side_follows_the_towel_s_proportions():
    # the same outline directions, but now the left side at L is the short one
    G, N1, L, N2 = [100, 0], [20, 130], [95, 200], [160, 60]
    t = towel_topology(_towel(G, N1, L, N2))
    assert t.best.lower_on == "left"


def test_a_square_towel_hanging_straight_is_a_tie():
    G, N1, L, N2 = [100, 0], [30, 70], [100, 140], [170, 70]
    t = towel_topology(_towel(G, N1, L, N2))
    assert t.ties >= 1 and len(t.configurations) > 1


def test_a_fold_from_the_grasp_point_is_read_as_a_fold():
    # a crease from G down the middle to the lowest side, inside the outline
    G, N1, L, N2 = [100, 0], [40, 60], [110, 200], [200, 150]
    t = towel_topology(_towel(G, N1, L, N2, [G, [120, 120]]))
    inner = [c for c in t.chains_at_grasp if not c.outer]
    assert inner and all(t.best.edge_sides[c.edges[0]] == FOLD for c in inner)


def _flat_folded_towel(front: bool):
    """A 240 x 160 px towel hanging flat by corner G, a flap folded along a line from G.

    Towel coordinates: G (0, 0), A (240, 0), L (240, 160), B (0, 160); the corner A is
    folded over the line from G to F (240, 40), behind the towel (hidden) or in front
    (its turned hems G-A' and A'-F in view). The image is turned so that the diagonal
    G -> L hangs straight down. Returns the graph and G, F, B in pixels.
    """
    G, A, L, B, F = (np.array(p, float) for p in ([0, 0], [240, 0], [240, 160], [0, 160],
                                                   [240, 40]))
    u = (F - G) / np.hypot(*(F - G))
    A2 = 2 * (A @ u) * u - A  # A mirrored in the fold line
    d = (L - G) / np.hypot(*(L - G))
    R = np.array([[d[1], -d[0]], [d[0], d[1]]])  # turns d onto (0, 1)
    px = {k: R @ v + [300, 20] for k, v in dict(G=G, L=L, B=B, F=F, A2=A2).items()}
    sides = [[px["G"], px["F"]], [px["F"], px["L"]], [px["L"], px["B"]],
             [px["B"], px["G"]]]
    if front:
        sides += [[px["G"], px["A2"]], [px["A2"], px["F"]]]
    graph = _graph_from_polylines([np.array(s) for s in sides], 2.0, px["G"])
    return graph, px


@pytest.mark.parametrize("front", [False, True])
def test_a_fold_on_the_outline_at_g_is_told_from_a_side_on_a_flat_towel(front):
    graph, px = _flat_folded_towel(front)
    t = towel_topology(graph)
    by_end = {tuple(np.round(t.graph.junction(c.end).xy)): t.best.chain_sides[c.end]
              for c in t.chains_at_grasp}
    assert by_end[tuple(np.round(px["B"]))] == UPPER  # it runs against L's lower side
    assert by_end[tuple(np.round(px["F"]))] == FOLD  # it runs against neither side at L
    if front:  # the flap's hem, mirrored in the fold, runs against the side at L
        assert by_end[tuple(np.round(px["A2"]))] == SIDE_AT_GRASP
    # without it, the outline indicator reads the outline chain G-F as a side (in
    # front, the folding axis G-F makes it a fold, and the flap's hem inside the outline
    # is read as a fold)
    # (and without the folding search, which reads it right on its own)
    base = TopologyParameters()
    off = towel_topology(graph, params=TopologyParameters(
        weights={**base.weights, "parallel_sides": 0.0}, fold_model=False))
    wrong = {tuple(np.round(off.graph.junction(c.end).xy)): off.best.chain_sides[c.end]
             for c in off.chains_at_grasp}
    if front:
        assert wrong[tuple(np.round(px["A2"]))] == FOLD
    else:
        assert wrong[tuple(np.round(px["F"]))] == SIDE_AT_GRASP


@pytest.mark.parametrize("seed", [[10, 28], [10, 48]])
def test_a_hem_two_layers_share_is_no_fold_on_a_flat_towel(seed, monkeypatch):
    # one fold through G: [10, 28] a flap folded in front, whose turned hem lies on the
    # cloth behind; [10, 48] a flap folded behind, peeking out past the front layer's hem
    towel = layered_towel(np.random.default_rng(seed))
    assert towel.folds == 1
    graph, names = without_kinds(towel.graph), side_names(towel.meta())
    t = towel_topology(graph)
    assert set(folding_axes(t.layers)) - t.folds  # shared, yet not taken for a fold
    row = score_topology(t, towel.graph, names)
    assert row["grasp_chains_correct"] == row["grasp_chains"] == 3
    assert score_arrangement(t, towel.meta()) is True  # the flap on its true half
    # the report's rule alone (every shared edge a fold, no folding searched for)
    # names the hem a fold
    monkeypatch.setattr(topology_module, "hem_axes", lambda *a, **k: frozenset())
    old = towel_topology(graph, params=TopologyParameters(fold_model=False))
    assert score_topology(old, towel.graph, names)["grasp_chains_correct"] < 3


@pytest.mark.parametrize("seed", [[10, 5], [0, 39]])
def test_chains_at_g_are_folds_when_both_sides_at_g_are_folded_away(seed, monkeypatch):
    # two and three folds through G: every chain at G is a fold line, the sides at G
    # hang folded out of view, and no chain at G runs against a side at L
    towel = layered_towel(np.random.default_rng(seed))
    graph, names = without_kinds(towel.graph), side_names(towel.meta())
    t = towel_topology(graph)
    assert set(t.best.chain_sides.values()) == {FOLD}
    assert score_topology(t, towel.graph, names)["strict_correct"]
    # without the rule (and without the folding search) the outline indicator reads an
    # outline fold as a side
    monkeypatch.setattr(topology_module, "hidden_sides_at_grasp",
                        lambda *a, **k: frozenset())
    off = towel_topology(graph, params=TopologyParameters(fold_model=False))
    assert not score_topology(off, towel.graph, names)["strict_correct"]


def test_a_chain_runs_straight_within_its_bend_and_length():
    line = np.array([[0.0, 0.0], [50.0, 0.4], [100.0, 0.0]])
    assert topology_module._runs_straight(line, 0.01)
    assert not topology_module._runs_straight(line, 0.001)
    assert not topology_module._runs_straight(line, 0.01, length=120.0)
    assert not topology_module._runs_straight(np.zeros((2, 2)), 0.01)  # no chord


def test_a_chain_s_points_run_in_order_from_its_start():
    # two edges from junction 0 to 2 through 1, the second drawn backwards
    e0 = TowelEdge(0, np.array([[0.0, 0.0], [10.0, 0.0]]), (0, 1))
    e1 = TowelEdge(1, np.array([[30.0, 0.0], [20.0, 0.0], [10.0, 0.0]]), (2, 1))
    g = EdgeGraph((e0, e1), (Junction(0, e0.polyline[0], (0,)),
                             Junction(1, e0.polyline[1], (0, 1)),
                             Junction(2, e1.polyline[0], (1,))))
    chain = Chain(0, 2, (0, 1), 30.0, "left", 0.0, True)
    assert _chain_polyline(g, chain)[:, 0].tolist() == [0, 10, 10, 20, 30]


def test_named_sides_put_a_layer_on_their_half():
    # lower side on the image right: it and the side at G on the right half, the upper
    # side and the side at L on the left
    config = TowelConfiguration("right", {}, {1: LOWER, 2: SIDE_AT_GRASP, 3: UPPER,
                                              4: SIDE_AT_LOWEST, 5: FOLD}, {}, 0.0)
    layers = [Layer((0, 1, 2), (1, 2, 9)), Layer((0, 1, 2), (3, 5, 9)),
              Layer((0, 1, 2), (5, 9)), Layer((0, 1, 2), (2, 3))]
    # the last holds sides of both halves, the third none
    assert named_halves(layers, config) == {0: "right", 1: "left"}
    # edge 2 a hem of the diagonal layer that the last layer only shares with it
    assert named_halves(layers, config, unowned=frozenset({2})) == {
        0: "right", 1: "left", 3: "left"}


def test_a_graph_that_does_not_hang_is_an_error():
    edge = TowelEdge(0, np.array([[0.0, 50.0], [80.0, 50.0]]), (0, 1))
    g = EdgeGraph((edge,), (Junction(0, edge.polyline[0], (0,)),
                            Junction(1, edge.polyline[1], (0,))), np.array([300.0, 10.0]))
    with pytest.raises(TowelTopologyError, match="grasp point"):
        towel_topology(g)
    with pytest.raises(TowelTopologyError, match="no grasp pixel"):
        towel_topology(EdgeGraph(g.edges, g.junctions))


def test_sides_that_stop_beside_a_hidden_grasp_point_are_still_read():
    # a gripper hides the corner: both sides stop 22 px from the grasp point, sideways
    G, N1, L, N2 = [100, 0], [40, 90], [110, 200], [190, 120]
    sides = [[[80, 10], N1], [N1, L], [L, N2], [N2, [120, 10]]]
    g = _graph_from_polylines([np.array(q, float) for q in sides], 2.0, G)
    t = towel_topology(g)
    assert sorted(t.best.chain_sides.values()) == [SIDE_AT_GRASP, UPPER]
    sides = [[[70, 22], N1], [N1, L], [L, [160, 120]], [[160, 120], [130, 22]]]
    far = _graph_from_polylines([np.array(q, float) for q in sides], 2.0, G)
    with pytest.raises(TowelTopologyError, match="no edge reaches the grasp point"):
        towel_topology(far)  # 37 px away and not aimed at it: not the grasp point


def test_edges_aimed_at_a_grasp_point_from_a_junction_below_it_are_read():
    # the corner's narrow tip left out of the mask: the two edges converging at G meet
    # a short piece across the tip 40 px below it, so neither has a free upper end
    G, L = [100, 0], [105, 260]
    tip = [[[97, 40], [103, 40]], [[97, 40], [60, 200]], [[103, 40], [142, 190]],
           [[60, 200], L], [[142, 190], L]]
    g = _graph_from_polylines([np.array(q, float) for q in tip], 2.0, G)
    t = towel_topology(g)
    assert len(t.chains_at_grasp) == 2 and len(t.configurations) > 0
    # from a junction, as from a free end, only edges aimed at G are extended
    sideways = [[[66, 24], [76, 24]], [[66, 24], [36, 92]], [[76, 24], [150, 120]]]
    with pytest.raises(TowelTopologyError, match="no edge reaches the grasp point"):
        towel_topology(_graph_from_polylines([np.array(q, float) for q in sideways], 2.0,
                                             G))


def test_layers_across_a_folding_axis_from_the_grasp_point_lie_on_opposite_halves():
    from garment_perception.towel.topology import (
            opposite_sides,
        rank_configurations,
    )

    # two triangles hanging from G (junction 0) sharing the fold edge 11
    layers = [Layer((1, 0, 2), (10, 11, 12)), Layer((3, 0, 2), (13, 11, 14))]
    assert opposite_sides(layers, folding_axes(layers), grasp=0) == [(0, 1)]
    assert opposite_sides(layers, folding_axes(layers), grasp=9) == []
    g_chains = (Chain(0, 1, (10,), 100.0, "left", 0.5, True),
                Chain(0, 3, (13,), 120.0, "right", 0.5, True))
    ranked, _ = rank_configurations(g_chains, (), frozenset(), TopologyParameters(),
                                    apart=((0, 1),), keep=100)
    for c in ranked:
        a, b = c.edge_sides[10], c.edge_sides[13]
        assert a == FOLD or a != b
    assert len(ranked) == 2 * (9 - 2)  # upper/upper and side/side are ruled out


def _label_folds(graph, *polylines):
    """The graph with the edges drawn along ``polylines`` labelled as folds."""
    from dataclasses import replace

    ends = [{tuple(np.round(p, 6)) for p in np.asarray(q, float)} for q in polylines]
    edges = tuple(replace(e, kind="fold") if {tuple(np.round(p, 6)) for p in e.ends} in ends
                  else e for e in graph.edges)
    return EdgeGraph(edges, graph.junctions, graph.grasp_pixel, graph.image_size)


def test_an_edge_the_graph_labels_as_a_fold_is_a_fold_and_not_the_outline():
    # a crease leaving L further out than the side L-N1: drawn alone it looks like the
    # outline at L; labelled as a fold it leaves the sides at L to L-N1 and L-N2
    G, N1, L, N2 = [100, 0], [40, 60], [110, 200], [200, 150]
    P = [10, 150]
    plain = towel_topology(_towel(G, N1, L, N2, [L, P]))
    key = lambda a, b: frozenset((tuple(a), tuple(b)))  # noqa: E731
    assert _names(plain)[key(L, P)] != FOLD and _names(plain)[key(N1, L)] == FOLD
    labelled = towel_topology(_label_folds(_towel(G, N1, L, N2, [L, P]), [L, P]))
    names = _names(labelled)
    assert names[key(L, P)] == FOLD
    assert names[key(L, N2)] == LOWER and names[key(N1, L)] == SIDE_AT_LOWEST
    assert all(not c.outer for c in labelled.chains_at_lowest
               if set(c.edges) & labelled.folds)


def test_a_chain_extended_along_a_hidden_stretch_is_named_by_its_visible_part():
    from garment_perception.bench.towel import _TruthLabels

    fold = TowelEdge(0, np.array([[0.0, 100.0], [0.0, 60.0]]), (0, 1), "fold")
    truth = EdgeGraph((fold,), (Junction(0, fold.polyline[0], (0,)),
                                Junction(1, fold.polyline[1], (0,))), np.array([50.0, 0.0]))
    # found: the fold, then a straight guess up to the grasp point, 1.5 times as long
    found = TowelEdge(0, np.array([[0.0, 100.0], [0.0, 60.0], [50.0, 0.0]]), (0, 1))
    graph = EdgeGraph((found,), truth.junctions, truth.grasp_pixel)
    chain = Chain(0, 1, (0,), 118.0, "left", 0.0, True)
    labels = _TruthLabels(truth, {}, 5.0)
    assert labels.chain(graph, chain) == "none"
    assert labels.chain(graph, chain, matched=True) == FOLD


def test_a_side_that_goes_behind_a_fold_far_below_the_grasp_point_is_not_extended():
    from garment_perception.towel.topology import TopologyParameters

    # the side at L runs up from L and stops 150 px below G, pointing at it: the rest
    # of it is hidden behind a fold, not behind the gripper
    G, L, N2 = [100, 0], [110, 300], [40, 60]
    sides = [[G, N2], [N2, L], [L, [135, 220], [120, 150]]]
    g = _graph_from_polylines([np.array(s, float) for s in sides], 2.0, G)
    t = towel_topology(g)
    right = next(c for c in t.chains_at_lowest if c.side == "right")
    assert right.end != t.grasp and t.best.edge_sides[right.edges[0]] in (LOWER,
                                                                          SIDE_AT_LOWEST)
    # with any reach, it is extended to G: a side from L to G, which can only be a fold
    anyway = towel_topology(g, params=TopologyParameters(extend_reach=None))
    right = next(c for c in anyway.chains_at_lowest if c.side == "right")
    assert right.end == anyway.grasp


def test_a_chain_running_up_from_l_along_the_diagonal_is_a_fold_not_a_side():
    from garment_perception.towel.topology import TopologyParameters

    # the side L-N2 is hidden; a crease runs up from L within 2 degrees of the diagonal
    G, N1, L, N2, P = [100, 0], [40, 60], [110, 200], [200, 150], [108, 100]
    sides = [[G, N1], [N1, L], [L, P], [G, N2]]
    g = _graph_from_polylines([np.array(s, float) for s in sides], 2.0, G)
    key = lambda a, b: frozenset((tuple(a), tuple(b)))  # noqa: E731
    crease = towel_topology(g, params=TopologyParameters(side_angle=0.0))
    assert _names(crease)[key(L, P)] != FOLD  # read as the outline, as it is outermost
    t = towel_topology(g, params=TopologyParameters(side_angle=5.0))
    assert _names(t)[key(L, P)] == FOLD
    assert _names(t)[key(N1, L)] in (LOWER, SIDE_AT_LOWEST)
    assert [c.outer for c in t.chains_at_lowest].count(True) == 1
    # a lone chain at L is its side, however it runs
    lone = _graph_from_polylines([np.array(s, float) for s in ([G, P], [P, L])], 2.0, G)
    assert any(c.outer for c in towel_topology(
        lone, params=TopologyParameters(side_angle=5.0)).chains_at_lowest)


def test_a_chain_a_few_pixels_long_at_a_corner_is_scored_by_its_direction():
    # the truth: the side at L (v1) runs 3 px from L, then a fold goes up from its end;
    # the chain found along the side runs on 5 px past it beside the fold. Its points
    # lie nearer the fold's than the side's; only its direction says which it is.
    L = np.array([200.0, 300.0])
    truth = EdgeGraph(
        [TowelEdge(0, np.array([L, L + [-2.0, -2.0]]), (0, 1), kind="hem", side="v1"),
         TowelEdge(1, np.array([L, L + [80.0, -40.0]]), (0, 2), kind="hem", side="u1"),
         TowelEdge(2, np.array([L + [-2.0, -2.0], L + [-2.0, -90.0]]), (1, 3),
                   kind="fold")],
        [Junction(0, L, (0, 1)), Junction(1, L + [-2.0, -2.0], (0, 2)),
         Junction(2, L + [80.0, -40.0], (1,)), Junction(3, L + [-2.0, -90.0], (2,))])
    found = EdgeGraph([TowelEdge(0, np.array([L, L + [-4.0, -7.0]]), (0, 1))],
                      [Junction(0, L, (0,)), Junction(1, L + [-4.0, -7.0], (0,))])
    labels = _TruthLabels(truth, {"v1": SIDE_AT_LOWEST, "u1": LOWER}, 5.0)
    assert labels.chain(found, Chain(0, 1, (0,), 8.1, "left", 0.0, True)) == SIDE_AT_LOWEST
    assert labels.chain(truth, Chain(0, 2, (1,), 89.0, "right", 0.0, True)) == LOWER
