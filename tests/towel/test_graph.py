import json
from pathlib import Path

import numpy as np
import pytest

from garment_perception.errors import DatasetError
from garment_perception.towel import (
    HORIZONTAL,
    LEFT,
    RIGHT,
    VERTICAL,
    EdgeGraph,
    direction_category,
    link_edges,
    read_edge_graph,
    split_by_direction,
)

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures" / "sim"


@pytest.mark.parametrize(("p", "q", "expected"), [
    ([0, 0], [0, 10], VERTICAL), ([0, 10], [0, 0], VERTICAL),
    ([0, 10], [10, 0], RIGHT), ([10, 0], [0, 10], RIGHT),   # upper end to the right: "/"
    ([0, 0], [10, 10], LEFT), ([0, 0], [10, 1], HORIZONTAL),
    ([0, 0], [10, -1], HORIZONTAL),
])
def test_directions_follow_the_report_in_either_order(p, q, expected):
    assert direction_category(p, q) == expected


def test_the_tolerance_moves_the_borders():
    assert direction_category([0, 0], [5, 10], tolerance=20) == LEFT      # 26.6 deg off
    assert direction_category([0, 0], [5, 10], tolerance=30) == VERTICAL
    assert direction_category([0, 0], [3, 10], tolerance=20) == VERTICAL  # 16.7 deg off
    with pytest.raises(ValueError, match="tolerance"):
        direction_category([0, 0], [1, 1], tolerance=60)
    with pytest.raises(ValueError, match="two distinct points"):
        direction_category([1, 1], [1, 1])


def test_simulated_graphs_read_and_round_trip():
    for path in sorted(FIXTURES.glob("towel-*/edge_graph.json")):
        g = read_edge_graph(path)
        again = EdgeGraph.from_dict(json.loads(json.dumps(g.to_dict())))
        assert [e.side for e in again.edges] == [e.side for e in g.edges]
        assert np.allclose(again.grasp_pixel, g.grasp_pixel, atol=0.01)  # 2 decimals
        assert g.lowest_junction().xy[1] == max(j.xy[1] for j in g.junctions)


def test_bad_graph_files_are_refused_with_the_reason(tmp_path):
    with pytest.raises(DatasetError, match="no such"):
        read_edge_graph(tmp_path / "missing.json")
    (tmp_path / "bad.json").write_text("{not json")
    with pytest.raises(DatasetError, match="not a JSON"):
        read_edge_graph(tmp_path / "bad.json")
    broken = {"edges": [{"id": 0, "polyline": [[0, 0], [0, 9]], "junctions": [0, 7]}],
              "junctions": [{"id": 0, "xy": [0, 0], "edges": [0]}]}
    (tmp_path / "dangling.json").write_text(json.dumps(broken))
    with pytest.raises(DatasetError, match="junction 7"):
        read_edge_graph(tmp_path / "dangling.json")
    broken["edges"][0]["polyline"] = [[0, 0]]
    with pytest.raises(DatasetError, match="two or more"):
        EdgeGraph.from_dict(broken)
    with pytest.raises(DatasetError, match="format"):
        EdgeGraph.from_dict({"format": "other/1", "edges": [], "junctions": []})


def test_pieces_join_into_edges_and_junctions():
    # a vertical hem in two pieces, a fold inclined right starting at its upper end, and
    # a horizontal piece ending on the hem's middle
    g = link_edges([[[0, 0], [0, 48]], [[0, 53], [0, 100]], [[2, 2], [40, -40]],
                    [[50, 30], [4, 30]]], join_distance=8)
    cats = sorted(e.category() for e in g.edges)
    assert cats == ["horizontal", "right", "vertical", "vertical"]  # the hem split at 30
    degrees = sorted(j.degree for j in g.junctions)
    assert degrees == [1, 1, 1, 2, 3]
    top = min(g.junctions, key=lambda j: j.xy[1] if j.degree == 2 else np.inf)
    # where the hem's line (x = 0) and the fold's line through (2, 2) cross
    assert np.allclose(top.xy, [0, 2 + 42 * 2 / 38])
    for e in top.edges:  # and both edges end there
        assert np.allclose(min(g.edge(e).ends, key=lambda p: np.hypot(*(p - top.xy))),
                           top.xy)


def test_bent_hems_are_split_where_their_direction_changes():
    g = read_edge_graph(FIXTURES / "towel-corner-0000" / "edge_graph.json")
    s = split_by_direction(g)
    assert len(s.edges) >= len(g.edges)
    for e in s.edges:
        cats = {direction_category(a, b) for a, b in zip(e.polyline[:-1], e.polyline[1:],
                                                          strict=True)
                if np.hypot(*(b - a)) >= 10}
        assert len(cats) <= 1
    assert {e.side for e in s.edges} == {e.side for e in g.edges}
    assert sum(e.length for e in s.edges) == pytest.approx(sum(e.length for e in g.edges))
