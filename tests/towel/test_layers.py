import numpy as np
import pytest

from garment_perception.towel.graph import EdgeGraph
from garment_perception.towel.junctions import _graph_from_polylines
from garment_perception.towel.layers import attach_to_grasp, decompose_layers


def _graph(sides, grasp=None):
    g = _graph_from_polylines([np.array(s, float) for s in sides], 2.0)
    return EdgeGraph(g.edges, g.junctions, None if grasp is None else np.array(grasp, float))


def test_a_fold_across_a_hanging_square_makes_two_triangles():
    top, left, right, low = [50, 0], [0, 50], [100, 50], [50, 100]
    layers = decompose_layers(_graph([[top, left], [top, right], [left, low], [right, low],
                                      [left, right]]))
    assert [layer.kind for layer in layers] == ["triangle", "triangle"]
    assert layers[0].lowest != layers[1].lowest  # a lower junction serves one layer


def test_a_quadrangle_closes_on_a_common_upper_junction():
    top, a, b, low = [50, 0], [10, 60], [90, 55], [55, 120]
    (layer,) = decompose_layers(_graph([[low, a], [low, b], [a, top], [b, top]]))
    assert layer.kind == "quadrangle" and len(layer.edges) == 4
    assert np.allclose(layer.polygon(_graph([[low, a], [low, b], [a, top], [b, top]]))[0],
                       low, atol=1)


def test_a_curved_side_is_one_side_not_two_corners():
    # a triangle whose left side is cut into three edges as it curves, and whose bottom
    # is cut in two at its middle: six edges, three corners
    top, low = [50, 0], [50, 100]
    g = _graph([[top, [20, 40]], [[20, 40], [12, 70]], [[12, 70], [10, 100]],
                [[10, 100], low], [top, [90, 100]], [[90, 100], low]])
    (layer,) = decompose_layers(g)
    assert layer.kind == "triangle" and len(layer.edges) == 6
    corners = layer.polygon(g)
    assert sorted(map(tuple, np.round(corners).astype(int).tolist())) == [
        (10, 100), (50, 0), (90, 100)]


def test_edges_near_or_aimed_at_the_grasp_point_start_at_it():
    grasp = [50, 0]
    # one side ends 6 px from the grasp point; the other is hidden above y = 40 but
    # points at the grasp point
    g = _graph([[[54, 4], [0, 60]], [[80, 40], [100, 60]], [[0, 60], [50, 100]],
                [[100, 60], [50, 100]]], grasp=grasp)
    attached = attach_to_grasp(g)
    gid = attached.junctions[-1].id
    assert np.allclose(attached.junctions[-1].xy, grasp)
    assert len(attached.junction(gid).edges) == 2
    (layer,) = decompose_layers(attached)
    assert layer.kind == "quadrangle" and gid in layer.junctions
    with pytest.raises(ValueError, match="grasp"):
        attach_to_grasp(_graph([[[0, 0], [0, 10]]]))


def test_a_graph_without_closed_layers_gives_none():
    assert decompose_layers(_graph([[[0, 0], [0, 50]], [[10, 0], [40, 60]]])) == []


def test_a_folded_over_corner_leaves_a_pentagon_beyond_the_report():
    # a towel hanging from G with its right corner folded over: the outline is
    # G - left - L - r_low - r_high (the demo towel's shape)
    G, left, L, r_low, r_high = [320, 40], [172, 211], [344, 438], [418, 370], [440, 214]
    g = _graph([[G, left], [left, L], [L, r_low], [r_low, r_high], [r_high, G]])
    assert decompose_layers(g) == []  # the report's triangles and quadrangles
    (layer,) = decompose_layers(g, max_corners=5)
    assert layer.kind == "pentagon" and len(layer.edges) == 5
    assert np.allclose(layer.polygon(g)[0], L, atol=1)


def test_a_concave_outline_is_no_layer():
    G, left, L, dent, r_high = [320, 40], [172, 211], [344, 438], [300, 300], [440, 214]
    g = _graph([[G, left], [left, L], [L, dent], [dent, r_high], [r_high, G]])
    assert decompose_layers(g, max_corners=6) == []


def test_the_layer_size_limit_is_checked():
    with pytest.raises(ValueError, match="max_corners"):
        decompose_layers(_graph([[[0, 0], [0, 50]]]), max_corners=7)
