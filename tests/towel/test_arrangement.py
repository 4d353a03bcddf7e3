import json
import math

import numpy as np
import pytest

from garment_perception.towel.arrangement import (
    LayerArrangement,
    arrange_layers,
    convexity_rule,
    figure8_exception,
    hanging_neighbours,
    length_difference_indicator,
)

G, L = (100.0, 0.0), (100.0, 200.0)
# the diagonal layer, a large layer and a small one hanging on the image left
D = np.array([[100, 200], [60, 120], [100, 40], [140, 120]], float)
BIG = np.array([[60, 120], [0, 80], [80, 80]], float)      # longest edge 80, along D's
SMALL = np.array([[0, 80], [-20, 60], [0, 50]], float)     # longest edge about 30


def _all(polygons, **options):
    found, _ = arrange_layers(polygons, 0, grasp_xy=G, lowest_xy=L, keep=1000, **options)
    return found


def test_every_arrangement_is_kept_and_the_halves_cover_the_layers():
    found = _all([D, BIG, SMALL])
    # 3! = 6 ordered splits of two layers over two halves, less the two with the small
    # layer between the diagonal layer and the large one (the convexity rule)
    assert len(found) == 6 - 2
    for a in found:
        assert sorted(a.order) == [0, 1, 2] and a.order.count(0) == 1


def test_convexity_keeps_the_larger_layer_nearer_the_diagonal():
    found = _all([D, BIG, SMALL])
    assert any(half == (1, 2) for a in found for half in (a.left, a.right))
    assert not any(half == (2, 1) for a in found for half in (a.left, a.right))
    assert convexity_rule([[80.0, 30.0], [30.0, 80.0]]).tolist() == [True, False]


def test_layers_sharing_a_folding_axis_lie_side_by_side():
    found = _all([D, BIG, SMALL], fold_pairs=[(1, 2)])
    assert found and all({1, 2} in ({a, b} for a, b in a.joins()) for a in found)


def test_layers_that_must_be_apart_lie_on_different_halves():
    found = _all([D, BIG, SMALL], apart=[(1, 2)])
    assert found and all({1, 2} not in (set(a.left), set(a.right)) for a in found)


def test_a_layer_lies_unmirrored_unless_something_says_otherwise():
    best = _all([D, BIG])[0]
    assert best.left == (1,) and best.mirrored == ()
    flipped = BIG * [-1, 1] + [200, 0]  # the same layer hanging on the right
    best = _all([D, flipped])[0]
    assert best.right == (1,) and best.mirrored == ()


def test_a_layer_whose_edges_name_a_side_lies_on_that_side_s_half():
    # hanging on the image left, but holding a side of the right half: folded across
    best = _all([D, BIG], named_halves={1: "right"})[0]
    assert best.right == (1,) and best.mirrored == (1,)
    assert best.indicators["named_sides"] == 1.0


def _triangle(p, q, at):
    """A triangle with sides 100, ``p`` and ``q``, shifted by ``at``."""
    x = (100 ** 2 + p ** 2 - q ** 2) / 200
    return np.array([[0, 0], [100, 0], [x, np.sqrt(p ** 2 - x ** 2)]]) + at


def test_the_layer_with_the_matching_edge_is_joined_to_the_diagonal_layer():
    # two layers on the left, both longest edge 100; only one has an edge as long as D's
    d_edge = float(np.hypot(40, 80))
    match, other = _triangle(d_edge, 60, (-100, 20)), _triangle(60, 50, (-100, 120))
    assert length_difference_indicator(D, match) > length_difference_indicator(D, other)
    found = _all([D, match, other], weights={"neighbours": 0.0, "unmirrored_layers": 0.0})
    one_half = {a.left or a.right: a.score for a in found if not (a.left and a.right)}
    assert one_half[(1, 2)] > one_half[(2, 1)]


def test_neighbours_share_part_of_an_edge():
    assert hanging_neighbours(D, BIG)  # BIG's edge from (80, 80) to (60, 120) is on D's
    assert not hanging_neighbours(D, SMALL)


def test_the_report_s_figure_8_exceptions():
    neighbours = {frozenset((0, 1)), frozenset((2, 3))}
    folds = {frozenset((0, 2))}
    args = {"diagonal": 0, "neighbours": neighbours, "fold_pairs": folds}
    assert figure8_exception(0, 1, covers=set(), **args)      # the diagonal's neighbour
    assert figure8_exception(2, 3, covers={2}, **args)        # 2 covers D, folded from it
    assert not figure8_exception(2, 3, covers=set(), **args)  # 2 does not cover D
    assert not figure8_exception(1, 3, covers={2}, **args)    # not neighbours


def test_without_a_diagonal_layer_there_is_no_arrangement():
    assert arrange_layers([BIG], None, grasp_xy=G, lowest_xy=L) == ((), 0)
    assert arrange_layers([], 0, grasp_xy=G, lowest_xy=L) == ((), 0)


def test_the_towel_topology_lays_its_layers_out():
    from garment_perception.towel.junctions import _graph_from_polylines
    from garment_perception.towel.topology import towel_topology

    top, left, right, low = [50, 0], [0, 50], [100, 50], [50, 100]
    sides = [[top, left], [top, right], [left, low], [right, low], [left, right]]
    g = _graph_from_polylines([np.array(s, float) for s in sides], 2.0, top)
    t = towel_topology(g)
    assert t.diagonal is not None and len(t.layers) == 2
    best = t.arrangements[0]
    assert isinstance(best, LayerArrangement) and best.diagonal == t.diagonal
    assert sorted(best.order) == [0, 1]
    assert json.loads(json.dumps(t.to_dict()))["arrangement"]["diagonal"] == t.diagonal


@pytest.mark.parametrize("k", [0, 1, 3])
def test_the_number_of_arrangements_is_k_plus_one_factorial(k):
    # equal layers, no folds: no rule acts, every ordered split is kept
    polys = [D] + [BIG + [0, 10 * i] for i in range(k)]
    found, ties = arrange_layers(polys, 0, grasp_xy=G, lowest_xy=L, keep=10 ** 6)
    assert len(found) == math.factorial(k + 1)
    assert 0 <= ties < len(found)
