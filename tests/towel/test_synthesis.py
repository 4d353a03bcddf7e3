import numpy as np
import pytest
import shapely

from garment_perception.bench.towel import score_topology, side_names, without_kinds
from garment_perception.sim.layered import layered_towel
from garment_perception.towel.indicators import FOLD
from garment_perception.towel.junctions import _graph_from_polylines
from garment_perception.towel.synthesis import (
    FOLD_LINE,
    FoldExplanation,
    border_agreement,
    border_labels,
    explain_by_folds,
    fold_stack,
    foldings,
    layer_halves,
    unfolded_rectangle,
    visible_borders,
)
from garment_perception.towel.topology import TopologyParameters, towel_topology

G, L = np.array([320.0, 40.0]), np.array([300.0, 340.0])
SIDE = np.arctan2(-0.6, -0.8)  # the side at L running up and left


def _cross(a, b):
    return a[0] * b[1] - a[1] * b[0]


def _flat(rectangle):
    return [(shapely.Polygon(rectangle), np.eye(3))]


def _seen(pieces, rectangle):
    return [b for b, _ in visible_borders(pieces, rectangle)]


def _chains_at_g(seen):
    """The headings of the borders leaving G, and the two outermost."""
    at_g = [b for b in seen if shapely.distance(b, shapely.Point(G)) < 2.0]
    heads = [np.arctan2(*(shapely.get_coordinates(b)[[0, -1]] - G)[
        np.argmax(np.hypot(*(shapely.get_coordinates(b)[[0, -1]] - G).T))][::-1])
        for b in at_g]
    signed = [_cross(L - G, (np.cos(h), np.sin(h))) for h in heads]
    return heads, (heads[int(np.argmin(signed))], heads[int(np.argmax(signed))])


def test_the_unfolded_rectangle_has_the_diagonal_g_l_and_right_angles():
    R = unfolded_rectangle(G, L, SIDE)
    assert np.allclose(R[0], G) and np.allclose(R[2], L)
    for k in range(4):  # each corner a right angle
        a, b = R[k - 1] - R[k], R[(k + 1) % 4] - R[k]
        assert abs(a @ b) < 1e-6 * np.hypot(*a) * np.hypot(*b)
    side = R[1] - L  # A lies on the side given at L
    assert abs(np.arctan2(side[1], side[0]) - SIDE) < 1e-9


def test_a_fold_keeps_the_towel_s_area_and_lays_the_flap_in_front_or_behind():
    R = unfolded_rectangle(G, L, SIDE)
    d = (R[1] + R[2]) / 2 - G  # from G to the middle of side A-L
    front = fold_stack(_flat(R), G, d, keep_xy=L, to_front=True)
    behind = fold_stack(_flat(R), G, d, keep_xy=L, to_front=False)
    area = shapely.Polygon(R).area
    for stack in (front, behind):
        assert len(stack) == 2
        assert sum(shapely.Polygon(p).area for p, _ in stack) == pytest.approx(area)
    # the flap is the piece that was turned over (its map is a reflection)
    assert np.linalg.det(front[0][1][:2, :2]) < 0 < np.linalg.det(front[1][1][:2, :2])
    assert np.linalg.det(behind[1][1][:2, :2]) < 0 < np.linalg.det(behind[0][1][:2, :2])
    # a line that misses the towel folds nothing
    assert fold_stack(_flat(R), G + [1000, 0], (0, 1), keep_xy=L, to_front=True) is None


def test_a_flat_towel_shows_its_four_sides_and_a_folded_one_its_fold():
    R = unfolded_rectangle(G, L, SIDE)
    assert sorted(k for _, k in visible_borders(_flat(R), R)) == [0, 1, 2, 3]
    d = (R[1] + R[2]) / 2 - G
    front = fold_stack(_flat(R), G, d, keep_xy=L, to_front=True)
    behind = fold_stack(_flat(R), G, d, keep_xy=L, to_front=False)
    for stack in (front, behind):
        labels = [k for _, k in visible_borders(stack, R)]
        assert FOLD_LINE in labels
    # in front, the flap's hems are seen on the cloth: side 0 (G-A), turned over
    assert 0 in [k for _, k in visible_borders(front, R)]
    # behind, the flap is hidden: side G-A is gone from view
    assert 0 not in [k for _, k in visible_borders(behind, R)]


def test_border_agreement_is_symmetric_and_drops_for_shifted_lines():
    a = [shapely.LineString([(0, 0), (100, 0)]), shapely.LineString([(0, 0), (0, 50)])]
    b = [shapely.LineString([(0, 0), (100, 0)])]
    assert border_agreement(a, b) == pytest.approx(border_agreement(b, a))
    assert border_agreement(a, a) == 1.0
    moved = [shapely.LineString([(0, 3), (100, 3)])]
    assert border_agreement(b, moved, tolerance=2.0) == 0.0
    assert border_agreement(b, moved, tolerance=4.0) == 1.0


@pytest.mark.parametrize("to_front", [True, False])
@pytest.mark.parametrize("toward", [0.3, 0.7])
def test_the_search_finds_the_fold_that_drew_the_edges(to_front, toward):
    # fold the rectangle along a line from G to a point on side A-L, draw what shows,
    # and search: the fold found is the one that drew it
    R = unfolded_rectangle(G, L, SIDE)
    d = R[1] + toward * (R[2] - R[1]) - G
    d /= np.hypot(*d)
    stack = fold_stack(_flat(R), G, d, keep_xy=L, to_front=to_front)
    seen = _seen(stack, R)
    heads, outer = _chains_at_g(seen)
    best = explain_by_folds(seen, G, L, SIDE, heads, outer=outer)
    assert best and all(len(e.folds) == 1 and e.agreement > 0.99 for e in best)
    for e in best:
        angle = np.degrees(np.arccos(min(abs(e.folds[0][1] @ d), 1.0)))
        assert angle < 0.1
    # each seen edge is named what drew it
    drawn = visible_borders(stack, R)
    labels = border_labels(best[0], [shapely.get_coordinates(b) for b, _ in drawn])
    assert labels == [k for _, k in drawn]


@pytest.mark.parametrize("seed", range(4))
def test_the_visible_borders_are_those_an_overlay_of_the_layers_leaves(seed):
    # the compiled kernel takes each layer as convex; GEOS takes nothing: on random
    # foldings (through G and lower down, flaps in front and behind) they agree
    rng = np.random.default_rng(seed)
    R = unfolded_rectangle(G, L, SIDE)
    stack = _flat(R)
    for _ in range(4):
        through_g = rng.random() < 0.7
        p = G if through_g else R[1] + rng.random() * (R[2] - R[1])
        angle = rng.uniform(0, np.pi)
        folded = fold_stack(stack, p, (np.cos(angle), np.sin(angle)),
                            keep_xy=L if through_g else G, to_front=rng.random() < 0.5)
        stack = folded or stack
    for pieces in (stack, stack[::-1]):
        found = shapely.union_all([b for b, _ in visible_borders(pieces, R)])
        front, expected = shapely.Polygon(), []
        for corners, _ in pieces:
            ring = shapely.Polygon(corners).exterior
            expected.append(shapely.difference(ring, front.buffer(0.5)))
            front = shapely.union(front, shapely.Polygon(corners))
        expected = shapely.union_all(expected)
        assert found.length == pytest.approx(expected.length, rel=1e-6, abs=1e-3)
        assert shapely.difference(found, expected.buffer(1e-6)).length < 1e-3
        assert shapely.difference(expected, found.buffer(1e-6)).length < 1e-3


@pytest.mark.parametrize("seed", range(6))
def test_the_flap_orders_worked_out_from_the_names_are_the_folded_stacks(seed):
    # every way the flaps went stacks the same layers: the orders the kernel works out
    # from the layers' names, without folding, are those that folding each way gives
    import itertools

    from garment_perception.towel._folds_nb import flap_orders_kernel
    from garment_perception.towel.synthesis import _as_stack

    rng = np.random.default_rng(seed)
    R = unfolded_rectangle(G, L, SIDE)
    lines = []
    while len(lines) < 1 + seed % 4:  # fold lines that cut the stack in two
        through_g = rng.random() < 0.7
        p = G if through_g else R[1] + rng.random() * (R[2] - R[1])
        angle = rng.uniform(0, np.pi)
        line = (p, (np.cos(angle), np.sin(angle)), L if through_g else G)
        if _fold_all(_as_stack(_flat(R)), [*lines, line], [True] * (len(lines) + 1)):
            lines.append(line)
    start = _as_stack(_flat(R))
    canonical = _fold_all(start, lines, [True] * len(lines))
    xy, starts, _, ids = canonical
    layers = [xy[a:b].tobytes() for a, b in zip(starts[:-1], starts[1:], strict=True)]
    orders = flap_orders_kernel(start[3], ids, len(lines))
    for row, fronts in zip(orders, itertools.product((True, False), repeat=len(lines)),
                           strict=True):
        xy, starts, _, _ = _fold_all(start, lines, fronts)
        assert [layers.index(xy[a:b].tobytes()) for a, b in
                zip(starts[:-1], starts[1:], strict=True)] == row.tolist()
    assert len(set(map(tuple, orders))) > 1


def _fold_all(stack, lines, fronts):
    from garment_perception.towel.synthesis import _fold

    for (p, d, keep), front in zip(lines, fronts, strict=True):
        stack = _fold(stack, p, d, keep, front)
        if stack is None:
            return None
    return stack


def test_a_seen_layer_s_area_inside_each_piece_is_the_overlay_s():
    # seen layers (triangles to pentagons, concave ones too) clipped by convex pieces:
    # the same areas as GEOS's intersection
    from garment_perception.towel._folds_nb import clipped_areas_kernel
    from garment_perception.towel.synthesis import _as_stack

    rng = np.random.default_rng(11)
    for _ in range(40):
        seen = [rng.uniform(0, 100, (rng.integers(3, 6), 2)) for _ in range(3)]
        seen = [np.asarray(shapely.get_coordinates(q.exterior))[:-1] for q in
                (shapely.Polygon(r).buffer(0) for r in seen) if isinstance(q, shapely.Polygon)
                and q.area > 0]
        pieces = [np.asarray(shapely.convex_hull(shapely.multipoints(
            rng.uniform(0, 100, (6, 2)))).exterior.coords)[:-1] for _ in range(4)]
        xy, starts, _, _ = _as_stack([(r, np.eye(3)) for r in seen])
        clip_xy, clip_starts, _, _ = _as_stack([(r, np.eye(3)) for r in pieces])
        areas = clipped_areas_kernel(xy, starts, clip_xy, clip_starts)
        expected = [[shapely.intersection(shapely.Polygon(a), shapely.Polygon(b)).area
                     for b in pieces] for a in seen]
        assert areas == pytest.approx(np.array(expected).reshape(areas.shape), abs=1e-9)


def test_a_fold_through_corners_on_its_line_to_rounding_loses_nothing():
    # a stack met on a held-out towel (three folds through G): G is a corner of every
    # layer, twice in one, a hair's breadth off the next fold line on either side;
    # read as crossings, those signs overran the kernel's buffer
    from garment_perception.towel._folds_nb import fold_stack_kernel

    def area(xy, starts):
        return sum(shapely.Polygon(xy[a:b]).area for a, b in zip(starts[:-1], starts[1:],
                                                                  strict=True))

    xy = np.array([[320.00000000000006, 40.0], [384.71884285277963, 271.17192110531954],
                   [234.85386474228727, 343.4849694788643],
                   [320.00000000000006, 40.00000000000014],
                   [342.7409171675167, 275.2301447312222],
                   [384.71884285277963, 271.1719211053196], [320.0, 40.00000000000006],
                   [320.0, 40.0], [234.85386474228721, 343.48496947886423],
                   [257.72872429198543, 378.84740457332333],
                   [456.15886442362887, 250.48911776944027]])
    starts = np.array([0, 3, 7, 11])
    folded, folded_starts, maps, _ = fold_stack_kernel(
        xy, starts, np.repeat(np.eye(3)[None], 3, axis=0), np.arange(3),
        np.array([320.0, 40.0]),
        np.array([0.26376924704679816, 0.9645858097195734]),
        np.array([257.72872429198543, 378.84740457332333]), True, 4.0)
    assert len(maps) == len(folded_starts) - 1 > 3
    assert area(folded, folded_starts) == pytest.approx(area(xy, starts), rel=1e-12)


def test_the_outline_gate_decides_as_an_overlay_of_the_layers_does():
    # the gate estimates the overlap by pixel rows, near its threshold again on finer
    # rows, and asks GEOS only nearer still: on random convex layers against a ragged
    # outline it decides as the overlay does, and each estimate lies well within the
    # margin it is trusted with
    from garment_perception.towel.synthesis import _as_stack, _OutlineGate

    rng = np.random.default_rng(5)
    t = np.linspace(0, 2 * np.pi, 300, endpoint=False)
    r = 120 + 10 * np.sin(5 * t) + rng.normal(0, 0.5, t.size)
    outline = shapely.Polygon(np.c_[320 + r * np.cos(t), 240 + r * np.sin(t)]).buffer(0)
    for _ in range(60):
        pieces = [np.asarray(shapely.convex_hull(shapely.multipoints(
            rng.uniform(200, 440, 2) + rng.normal(0, 60, (8, 2)))).exterior.coords)[:-1]
            for _ in range(rng.integers(1, 6))]
        pieces.append(np.asarray(outline.simplify(2).convex_hull.exterior.coords)[:-1])
        union = shapely.union_all([shapely.Polygon(p) for p in pieces])
        both = shapely.intersection(union, outline).area
        iou = both / (union.area + outline.area - both)
        xy, starts, _, _ = _as_stack([(p, np.eye(3)) for p in pieces])
        for threshold in (iou - 0.01, iou - 1e-3, iou - 1e-5, iou + 1e-5, iou + 1e-3,
                          iou + 0.01):
            gate = _OutlineGate(outline, threshold)
            assert gate.passes(xy, starts) == (iou >= threshold)
        for per_pixel, margin in zip((1, gate.fine), gate.margins, strict=True):
            assert abs(gate._iou(gate._rows(per_pixel), xy, starts) - iou) < margin / 3


def test_an_outline_no_folding_of_the_rectangle_gives_is_not_explained():
    # a triangle G-A-L: half the towel missing with no fold line to show for it
    R = unfolded_rectangle(G, L, SIDE)
    seen = [shapely.LineString(R[[0, 1]]), shapely.LineString(R[[1, 2]]),
            shapely.LineString(R[[2, 0]])]
    heads = [np.arctan2(*(R[1] - G)[::-1]), np.arctan2(*(L - G)[::-1])]
    assert explain_by_folds(seen, G, L, SIDE, heads, outer=tuple(heads),
                            max_folds=1) == ()
    assert explain_by_folds([], G, L, SIDE, heads, outer=tuple(heads)) == ()


def test_the_layer_holding_l_is_on_the_diagonal_and_the_flap_on_its_half():
    R = unfolded_rectangle(G, L, SIDE)
    d = (R[1] + R[2]) / 2 - G
    stack = fold_stack(_flat(R), G, d, keep_xy=L, to_front=True)
    seen = _seen(stack, R)
    heads = [np.arctan2(*(R[3] - G)[::-1]), np.arctan2(*d[::-1])]
    best = explain_by_folds(seen, G, L, SIDE, heads, outer=tuple(heads), max_folds=1)
    flap, rest = (p for p, _ in stack)
    halves = layer_halves(best[0], [flap, rest])
    a_left = _cross(L - G, R[1] - G) > 0  # the image side of G -> L that A lies on
    assert halves == {0: "left" if a_left else "right", 1: "diagonal"}


def test_tied_foldings_with_the_same_stack_are_read_once_and_each_counts_in_the_vote(
        monkeypatch):
    from dataclasses import replace

    import garment_perception.towel.topology as topology

    R = unfolded_rectangle(G, L, SIDE)
    d = (R[1] + R[2]) / 2 - G
    stack = fold_stack(_flat(R), G, d, keep_xy=L, to_front=True)
    heads = [np.arctan2(*(R[3] - G)[::-1]), np.arctan2(*d[::-1])]
    best = explain_by_folds(_seen(stack, R), G, L, SIDE, heads, outer=tuple(heads),
                            max_folds=1)[0]
    flap, rest = (p for p, _ in stack)
    # the same stack by another fold sequence, twice; and a stack with the flap's map
    # taken for the rest's, which puts both layers on the flap's half
    same = replace(best, folds=best.folds[::-1], to_front=(False,))
    other = replace(best, pieces=(best.pieces[0], (best.pieces[1][0], best.pieces[0][1])))
    lines = [np.array([G, R[3]]), np.array([G, G + d])]
    expected = [layer_halves(m, [flap, rest]) for m in (best, same, same, other)]
    calls = []

    def counted(explanation, polygons, **kw):
        calls.append(explanation)
        return layer_halves(explanation, polygons, **kw)

    monkeypatch.setattr(topology, "layer_halves", counted)
    reading, halves = topology._agreed((best, same, same, other), lines, [flap, rest])
    assert len(calls) == 2  # two stacks among the four foldings
    assert reading["left"].shape == (4, 2)
    assert (reading["left"][1] == reading["left"][0]).all()
    # three of four put the rest on the diagonal, one on the flap's half: the three win
    assert expected[3] != expected[0] and halves == expected[0]


def _one_fold_through_g(seed):
    """A seeded layered towel with one fold, through G (no lower fold)."""
    rng = np.random.default_rng([3, seed])
    return next(t for t in (layered_towel(rng, folds=1) for _ in range(20))
                if not any(e.kind == "fold" and min(np.hypot(*(e.polyline[[0, -1]] -
                           t.graph.grasp_pixel).T)) > 1.0 for e in t.graph.edges))


@pytest.mark.parametrize("seed", range(6))
def test_one_fold_through_g_is_named_right_on_layered_towels(seed):
    # seeded towels with one fold through G (no lower fold): the folding found names
    # every chain at G as the truth does
    towel = _one_fold_through_g(seed)
    graph, names = without_kinds(towel.graph), side_names(towel.meta())
    t = towel_topology(graph)
    assert t.fold_models and all(len(m.folds) == 1 for m in t.fold_models)
    row = score_topology(t, towel.graph, names)
    assert row["grasp_chains_correct"] == row["grasp_chains"]
    assert FOLD in t.best.chain_sides.values()


def test_no_folding_is_searched_for_where_the_towel_does_not_hang_flat():
    # the sides at L meet at 105 degrees, not 90: no rectangle has them as its sides
    G0, N1, L0, N2 = [100, 0], [40, 120], [110, 200], [190, 160]
    sides = [[G0, N1], [N1, L0], [L0, N2], [N2, G0]]
    graph = _graph_from_polylines([np.array(s, float) for s in sides], 2.0, G0)
    assert towel_topology(graph).fold_models == ()
    towel = layered_towel(np.random.default_rng([3, 0]), folds=1)
    off = towel_topology(without_kinds(towel.graph),
                         params=TopologyParameters(fold_model=False))
    assert off.fold_models == ()


@pytest.mark.parametrize("where, way", [((0.3, 0.3), (True, False)),
                                        ((0.6, 0.5), (False, False))])
def test_the_bound_on_agreement_skips_only_foldings_that_cannot_reach_it(where, way):
    # two folds through G (in the second case no folding tried from the chains at G
    # alone shows every edge): every folding skipped for `at_least` scores below it
    R = unfolded_rectangle(G, L, SIDE)
    stack = _flat(R)
    for (p, q), t, front in zip(((1, 2), (3, 2)), where, way, strict=True):
        stack = fold_stack(stack, G, R[p] + t * (R[q] - R[p]) - G, keep_xy=L,
                           to_front=front)
    seen = _seen(stack, R)
    heads, outer = _chains_at_g(seen)

    def key(e):
        return (tuple(tuple(np.round(d, 6)) for _, d in e.folds), e.to_front, e.turned)

    every = {key(e): (e.agreement, e.residual)
             for e in foldings(seen, G, L, SIDE, heads, outer=outer, max_folds=2)}
    kept = {key(e): (e.agreement, e.residual)
            for e in foldings(seen, G, L, SIDE, heads, outer=outer, max_folds=2,
                              at_least=0.98)}
    # a flap order is dropped as soon as its agreement is sure to fall short: the
    # others are scored in full, as without the bound
    reach = {k: v for k, v in every.items() if v[0] >= 0.98}
    assert every and kept == reach
    assert (max(a for a, _ in every.values()) > 0.99) == bool(reach)


def test_a_budget_stops_the_search_and_what_it_stopped_short_of_is_not_found():
    # two folds through G, the first line hidden by the second flap (found by the
    # second search): a budget keeps the foldings of the sequences tried first, and
    # one that ends before the right sequence finds nothing (it caps, it does not guess)
    R = unfolded_rectangle(G, L, SIDE)
    stack = _flat(R)
    for corner, t in ((1, 0.6), (3, 0.7)):
        stack = fold_stack(stack, G, R[corner] + t * (R[2] - R[corner]) - G, keep_xy=L,
                           to_front=True)
    seen = _seen(stack, R)
    heads, outer = _chains_at_g(seen)

    def searched(budget):
        return [(len(e.folds), e.to_front, e.turned, round(e.agreement, 9)) for e in
                foldings(seen, G, L, SIDE, heads, outer=outer, max_folds=2, budget=budget,
                         hidden_folds=True)]

    every = searched(None)
    assert searched(0) == [] and searched(10_000) == every
    kept = [searched(b) for b in range(1, 20)]
    assert all(k == every[:len(k)] for k in kept)  # a prefix: the first sequences
    reached = next(b for b, k in enumerate(kept, 1) if max((x[-1] for x in k), default=0) > 0.99)
    assert reached > 1
    found = explain_by_folds(seen, G, L, SIDE, heads, outer=outer, max_folds=2,
                             budget=reached)
    assert found and len(found[0].folds) == 2
    assert explain_by_folds(seen, G, L, SIDE, heads, outer=outer, max_folds=2,
                            budget=reached - 1) == ()


def test_a_fold_line_hidden_behind_the_flap_in_front_is_found_from_its_flap_s_side():
    # two folds through G, both flaps in front: the second flap hides the first fold
    # line, and the chain seen at G is the side the first fold turned over
    R = unfolded_rectangle(G, L, SIDE)
    lines = [R[1] + 0.6 * (R[2] - R[1]) - G, R[3] + 0.7 * (R[2] - R[3]) - G]
    stack = _flat(R)
    for d in lines:
        stack = fold_stack(stack, G, d, keep_xy=L, to_front=True)
    seen = _seen(stack, R)
    heads, outer = _chains_at_g(seen)
    shown = [e.agreement for e in foldings(seen, G, L, SIDE, heads, outer=outer,
                                           max_folds=2)]
    assert max(shown, default=0.0) < 0.98  # not from the lines seen at G alone
    best = explain_by_folds(seen, G, L, SIDE, heads, outer=outer, max_folds=2)
    assert best and all(len(e.folds) == 2 and e.agreement > 0.99 for e in best)
    for e in best:
        for (_, u), d in zip(e.folds, lines, strict=True):
            assert np.degrees(np.arccos(min(abs(u @ d) / np.hypot(*d), 1.0))) < 0.5


def test_the_second_search_shows_what_it_would_alone_when_it_takes_from_the_first():
    # the search with hidden fold lines takes what the first search's sequences showed
    # from it: the same foldings, in the same order, as the same search run alone
    from garment_perception.towel.synthesis import _foldings

    R = unfolded_rectangle(G, L, SIDE)
    stack = _flat(R)
    stack = fold_stack(stack, G, R[1] + 0.6 * (R[2] - R[1]) - G, keep_xy=L, to_front=True)
    seen = _seen(stack, R)
    heads, outer = _chains_at_g(seen)
    options = dict(outer=outer, max_folds=2, at_least=0.5)
    memo, alone_memo = {}, {}
    first = list(_foldings(seen, G, L, SIDE, heads, memo=memo, **options))
    tried_first = len(memo["setup"].tried)
    shared = list(_foldings(seen, G, L, SIDE, heads, hidden_folds=True, memo=memo,
                            **options))
    alone = list(_foldings(seen, G, L, SIDE, heads, hidden_folds=True, memo=alone_memo,
                           **options))
    assert first and [(f.names, f.to_front, f.turned, f.agreement, f.residual)
                      for f in shared] == [(f.names, f.to_front, f.turned, f.agreement,
                                            f.residual) for f in alone]
    # the sequences the first search tried were not tried again
    assert len(memo["setup"].tried) < tried_first + len(alone_memo["setup"].tried)


def test_the_creases_are_the_fold_lines_laid_flat_on_the_towel():
    R = unfolded_rectangle(G, L, SIDE)
    # the second fold line runs across the first flap too (four layers)
    P1, P2 = R[1] + 0.9 * (R[2] - R[1]), R[3] + 0.5 * (R[2] - R[3])
    stack = _flat(R)
    for p in (P1, P2):
        stack = fold_stack(stack, G, p - G, keep_xy=L, to_front=True)
    assert len(stack) == 4
    pieces = tuple(stack)
    creases = FoldExplanation(R, (), (True, True), False, pieces, 1.0).creases()
    lines = shapely.multilinestrings(creases)
    # the first fold's line, and the second's where the towel did not move, lie flat
    # as they were folded; the second also creased the flap turned over by the first
    for p in (P1, P2):
        assert shapely.LineString([G, p]).difference(lines.buffer(1e-6)).length < 1e-6
    assert lines.length > np.hypot(*(P1 - G)) + np.hypot(*(P2 - G)) + 1.0
    assert shapely.Polygon(R).buffer(1e-6).covers(lines)
    assert FoldExplanation(R, (), (), False, ((R, np.eye(3)),), 1.0).creases() == []


def _true_creases(meta):
    """The generator's creases, in pixels of the towel laid flat where its layer
    holding the lowest corner hangs."""
    w, h = meta["params"]["width"], meta["params"]["height"]
    u, v = meta["steps"][0]["uv"]
    far = shapely.Point((1 - u) * w, (1 - v) * h)
    pieces = [(np.array(p["flat_m"]), np.array(p["to_px"])) for p in meta["pieces"]]
    to_px = next(A for xy, A in pieces if shapely.Polygon(xy).buffer(1e-9).covers(far))
    out = []
    for xy, _ in pieces:
        for p, q in zip(xy, np.roll(xy, -1, axis=0), strict=True):
            on_side = any(abs(p[k] - s) < 1e-6 and abs(q[k] - s) < 1e-6
                          for k, s in ((0, 0.0), (0, w), (1, 0.0), (1, h)))
            if not on_side:
                out.append(np.array([p, q]) @ to_px[:, :2].T + to_px[:, 2])
    return shapely.multilinestrings(out)


@pytest.mark.parametrize("seed", range(3))
def test_the_creases_of_the_folding_found_are_the_towel_s_own(seed):
    towel = _one_fold_through_g(seed)
    truth = _true_creases(towel.meta())
    models = towel_topology(without_kinds(towel.graph)).fold_models
    assert models
    for m in models:
        assert shapely.hausdorff_distance(shapely.multilinestrings(m.creases()),
                                          truth) < 2.0


def test_the_picture_draws_the_creases_on_the_unfolded_towel():
    from dataclasses import replace

    from garment_perception.draw import draw_towel
    from garment_perception.towel import analyse_edge_graph

    graph = without_kinds(_one_fold_through_g(0).graph)
    result = analyse_edge_graph(graph)
    assert result.topology.fold_models
    unread = replace(result, topology=replace(result.topology, fold_models=()))
    w = graph.image_size[0]
    drawn, bare = (draw_towel(None, r)[:200, 2 * w:] for r in (result, unread))
    changed = np.any(drawn != bare, axis=2)  # the panel's unfolded towel, above its text
    assert changed.sum() > 100  # a dark line across it
    assert drawn[changed].mean() < bare[changed].mean() - 80


@pytest.mark.parametrize("way", [(True, True), (True, False), (False, True)])
def test_every_chain_seen_at_g_leaves_along_a_ray_the_folds_leave(way):
    from garment_perception.towel.synthesis import _leave_rays_along

    R = unfolded_rectangle(G, L, SIDE)
    lines = [R[1] + 0.6 * (R[2] - R[1]) - G, R[3] + 0.7 * (R[2] - R[3]) - G]
    stack = _flat(R)
    for d, front in zip(lines, way, strict=True):
        stack = fold_stack(stack, G, d, keep_xy=L, to_front=front)
    heads, _ = _chains_at_g(_seen(stack, R))
    sides = [np.arctan2(*(R[k] - G)[::-1]) for k in (1, 3)]
    angles = [np.arctan2(*d[::-1]) for d in lines]
    # the last fold 3 degrees off: its own line is seen at G, and now no ray meets it
    sequences = np.array([angles, [angles[0], angles[1] + np.radians(3.0)]])

    def passes(tolerance):
        return _leave_rays_along(sequences, np.array(heads), sides, L - G,
                                 np.radians(tolerance)).tolist()

    assert passes(0.01) == [True, False] and passes(2.0) == [True, False]
    assert passes(90.0) == [True, True]


def test_foldings_that_tie_and_name_the_chains_differently_are_reported():
    from garment_perception.towel import analyse_edge_graph

    def warned(towel):
        result = analyse_edge_graph(without_kinds(towel.graph))
        assert result.topology.fold_models
        return [w for w in result.warnings if "foldings of the unfolded towel" in w]

    # sample 109 of `garment simulate dataset --kind towel-layered --seed 10`: two
    # folds, four foldings show its edges, read two ways
    assert len(warned(layered_towel(np.random.default_rng([10, 109])))) == 1
    assert warned(_one_fold_through_g(0)) == []


def test_a_folding_that_agrees_only_fairly_well_sends_the_search_on(monkeypatch):
    # sample 21 of `garment simulate dataset --kind towel-layered --seed 0`: from the
    # fold lines seen at G the best folding agrees 0.99; one with a fold line hidden
    # behind a flap shows every edge
    from garment_perception.towel import synthesis

    graph = without_kinds(layered_towel(np.random.default_rng([0, 21])).graph)
    assert max(m.agreement for m in towel_topology(graph).fold_models) > 0.999
    monkeypatch.setattr(synthesis.explain_by_folds, "__kwdefaults__",
                        {**synthesis.explain_by_folds.__kwdefaults__, "confident": 0.98,
                         "near": 2.0})
    fair = towel_topology(graph).fold_models
    assert fair and 0.98 <= max(m.agreement for m in fair) < 0.995


def test_of_foldings_tied_within_the_tolerance_the_one_laid_closest_is_read(monkeypatch):
    # sample 42 of `garment simulate dataset --kind towel-layered --seed 11`: two folds;
    # other foldings lay their borders within the 2 px of the agreement too, a little
    # farther off, and name the chains at G otherwise
    from garment_perception.towel import synthesis

    towel = layered_towel(np.random.default_rng([11, 42]))
    graph, names = without_kinds(towel.graph), side_names(towel.meta())

    def right():
        row = score_topology(towel_topology(graph), towel.graph, names)
        return row["grasp_chains_correct"] == row["grasp_chains"]

    assert right()
    monkeypatch.setattr(synthesis.explain_by_folds, "__kwdefaults__",
                        {**synthesis.explain_by_folds.__kwdefaults__,
                         "near": 2.0, "residual_tie": 2.0})
    assert not right()


# --- what a depth image does to the edges near G -------------------------------------

def _cut_back_at_g(graph, by):
    """The graph with every edge from G stopping ``by`` pixels short of it."""
    from garment_perception.towel.graph import EdgeGraph, Junction, TowelEdge

    G_ = np.asarray(graph.grasp_pixel)
    edges = []
    for e in graph.edges:
        p = e.polyline.copy()
        for k, inner in ((0, 1), (-1, -2)):
            if np.hypot(*(p[k] - G_)) < 1e-6:
                d = p[inner] - p[k]
                p[k] = p[k] + by * d / np.hypot(*d)
        edges.append(TowelEdge(e.id, p, e.junctions, e.kind, e.side))
    xy = {}
    for e in edges:
        for j, end in zip(e.junctions, e.ends, strict=True):
            xy.setdefault(j, end)
    junctions = tuple(Junction(j.id, xy[j.id], j.edges) for j in graph.junctions)
    return EdgeGraph(tuple(edges), junctions, G_, graph.image_size)


def test_the_towel_s_silhouette_stands_in_for_faces_the_edges_leave_open():
    # the edges of a depth image stop short of G, where they converge closer than the
    # image resolves: the faces they close are open there, the mask's outline is not
    towel = layered_towel(np.random.default_rng([10, 109]), folds=1)
    g = _cut_back_at_g(without_kinds(towel.graph), 6.0)
    assert not towel_topology(g).fold_models
    outline = shapely.union_all([shapely.Polygon(p["polygon_px"]) for p in towel.pieces])
    assert towel_topology(g, outline=outline).fold_models


def test_a_stub_at_g_does_not_keep_the_folds_from_being_searched_for():
    # where two edges leave G at a narrow angle a depth image shows a short piece from
    # G that stops in a free end: it is neither edge, and the search goes on without it
    from garment_perception.towel.graph import EdgeGraph, Junction, TowelEdge

    towel = layered_towel(np.random.default_rng(1), folds=0)
    g = without_kinds(towel.graph)
    assert towel_topology(g).fold_models
    G_ = np.asarray(g.grasp_pixel)
    gid = next(j.id for j in g.junctions if np.hypot(*(j.xy - G_)) < 1e-6)
    side = g.edge(g.junction(gid).edges[0]).polyline
    far = side[-1] if np.hypot(*(side[0] - G_)) < 1e-6 else side[0]
    tip = G_ + 20.0 * (far - G_) / np.hypot(*(far - G_)) + [0.0, 1.0]  # along a side
    end = max(j.id for j in g.junctions) + 1
    stub = TowelEdge(max(e.id for e in g.edges) + 1, np.array([G_, tip]), (gid, end))
    junctions = tuple(Junction(j.id, j.xy, (*j.edges, stub.id) if j.id == gid else j.edges)
                      for j in g.junctions) + (Junction(end, tip, (stub.id,)),)
    with_stub = EdgeGraph((*g.edges, stub), junctions, G_, g.image_size)
    t = towel_topology(with_stub)
    assert len(t.chains_at_grasp) == 3 and t.fold_models
