"""Towels hanging from a corner as flat folded layers (the report's configurations)."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from garment_perception.bench.towel import run_towel_benchmark, side_names, without_kinds
from garment_perception.cli.main import app
from garment_perception.errors import DatasetError
from garment_perception.sim.layered import layered_towel, write_layered_towels
from garment_perception.towel import analyse_edge_graph
from garment_perception.towel.graph import EdgeGraph

#: the two sides at the corner opposite each held corner (u, v)
_SIDES_AT_L = {(0.0, 0.0): {"u1", "v1"}, (1.0, 1.0): {"u0", "v0"},
               (1.0, 0.0): {"u0", "v1"}, (0.0, 1.0): {"u1", "v0"}}


def _at(graph, xy, tol=0.5):
    return [e for e in graph.edges if min(np.hypot(*(e.ends - xy).T)) < tol]


@pytest.mark.parametrize("seed", range(4))
def test_an_unfolded_towel_hangs_by_its_diagonal_and_shows_its_four_sides(seed):
    towel = layered_towel(np.random.default_rng(seed), folds=0)
    g = towel.graph
    assert sorted(e.side for e in g.edges) == ["u0", "u1", "v0", "v1"]
    assert towel.layers == 1 and towel.folds == 0
    L = g.lowest_junction().xy
    # hanging from a corner, the centre of mass below it: the diagonal is vertical
    assert abs(L[0] - g.grasp_pixel[0]) < 1e-2
    assert np.hypot(*(L - g.grasp_pixel)) == pytest.approx(
        400 * np.hypot(towel.width, towel.height), abs=0.02)
    assert {e.side for e in _at(g, L)} == _SIDES_AT_L[towel.held]
    assert {e.side for e in _at(g, g.grasp_pixel)} == {"u0", "u1", "v0", "v1"} \
        - _SIDES_AT_L[towel.held]


@pytest.mark.parametrize("seed", range(12))
def test_a_folded_towel_keeps_the_report_s_premises_and_a_whole_graph(seed):
    towel = layered_towel(np.random.default_rng([7, seed]), folds=2)
    g = towel.graph
    again = EdgeGraph.from_dict(json.loads(json.dumps(g.to_dict())))  # checks it holds
    assert len(again.edges) == len(g.edges)
    ids = {j.id for j in g.junctions}
    for e in g.edges:
        assert set(e.junctions) <= ids and e.length > 0
        assert (e.kind == "hem") == (e.side is not None)
        for j, end in zip(e.junctions, e.ends, strict=True):
            assert np.allclose(g.junction(j).xy, end)
    assert any(e.kind == "fold" for e in g.edges)
    # the lowest point is the corner opposite the held one, the diagonal unbroken
    L = g.lowest_junction()
    assert {g.edge(k).side for k in L.edges} == _SIDES_AT_L[towel.held]
    assert np.hypot(*(L.xy - g.grasp_pixel)) == pytest.approx(
        400 * np.hypot(towel.width, towel.height), abs=0.02)
    assert _at(g, g.grasp_pixel)  # edges start at the held corner


def test_the_same_seed_draws_the_same_towel():
    a, b = (layered_towel(np.random.default_rng(3)) for _ in range(2))
    assert json.dumps(a.graph.to_dict()) == json.dumps(b.graph.to_dict())


def test_a_flat_towel_s_sides_are_read_from_its_graph():
    for seed in range(6):
        towel = layered_towel(np.random.default_rng(seed), folds=0)
        if max(towel.width, towel.height) < 1.2 * min(towel.width, towel.height):
            continue  # near-square: the report says the lower side cannot be told
        best = analyse_edge_graph(without_kinds(towel.graph)).topology.best
        names = side_names(towel.meta())
        found = {best.edge_sides[e.id] for e in towel.graph.edges}
        assert found == {names[e.side] for e in towel.graph.edges}


def test_a_folder_of_layered_towels_is_scored_from_the_graphs_only(tmp_path):
    write_layered_towels(tmp_path, 6, seed=0)
    r = run_towel_benchmark(tmp_path, from_graph=True)
    assert r["n"] == 6 and not r["failures"] and not r["skipped"]
    assert r["grasp_success_rate"] is None and r["corner_error_px"] is None
    assert 0 <= r["topology_correct"] <= 6
    # the counts per number of folds add up to the totals
    by = r["by_folds"]
    assert sum(c["n"] for c in by.values()) == 6
    assert sum(c["topology_correct"] for c in by.values()) == r["topology_correct"]
    assert sum(c["configuration_correct"] for c in by.values()) == r["configuration_correct"]
    assert {str(t["folds"]) for t in r["per_towel"]} == set(by)
    with pytest.raises(DatasetError, match="--from-graph"):
        run_towel_benchmark(tmp_path)


def test_the_cli_writes_and_benchmarks_layered_towels(tmp_path):
    runner = CliRunner()
    r = runner.invoke(app, ["simulate", "dataset", "--kind", "towel-layered", "--n", "4",
                            "--seed", "2", "--out", str(tmp_path / "set")])
    assert r.exit_code == 0, r.output
    assert "wrote 4 layered towels" in r.output
    out = tmp_path / "r.json"
    r = runner.invoke(app, ["bench", "towel", "--data", str(tmp_path / "set"),
                            "--from-graph", "--json", str(out)])
    assert r.exit_code == 0, r.output
    assert "corners and grasps not scored" in " ".join(r.output.split())
    assert json.loads(out.read_text())["n"] == 4
    r = runner.invoke(app, ["bench", "towel", "--data", str(tmp_path / "set")])
    assert r.exit_code == 1 and "--from-graph" in r.output


def test_the_arrangement_score_reads_which_half_each_layer_is_on():
    from dataclasses import replace

    from garment_perception.bench.towel import score_arrangement

    flips = 0
    for seed in range(40):
        towel = layered_towel(np.random.default_rng([5, seed]), folds=1)
        t = analyse_edge_graph(without_kinds(towel.graph)).topology
        right = score_arrangement(t, towel.meta())
        best = t.arrangements[0] if t.arrangements else None
        if not right or len(best.left) + len(best.right) != 1:
            continue
        # the one layer on the other half is on the wrong one
        twin = replace(best, left=best.right, right=best.left)
        assert score_arrangement(replace(t, arrangements=(twin,)), towel.meta()) is False
        flips += 1
    assert flips >= 5
    assert score_arrangement(t, {**towel.meta(), "pieces": []}) is None


def test_a_diagonal_layer_mostly_behind_flaps_is_still_matched_to_its_piece():
    import shapely

    from garment_perception.bench.towel import score_arrangement

    scored = 0
    for seed in (0, 17, 18, 34, 52):  # [6, seed]: flaps hide most of the diagonal piece
        towel = layered_towel(np.random.default_rng([6, seed]), folds=2)
        t = analyse_edge_graph(without_kinds(towel.graph)).topology
        found = shapely.Polygon(t.layers[t.diagonal].polygon(t.graph)).buffer(0)
        pieces = [shapely.Polygon(p["polygon_px"]).buffer(0) for p in towel.pieces]
        whole = [shapely.intersection(found, p).area / shapely.union(found, p).area
                 for p in pieces]
        k = int(np.argmax(whole))
        assert whole[k] > 0.99  # found whole, its outline running on behind the flaps
        in_front = shapely.union_all(pieces[:k])  # pieces are listed front to back
        assert shapely.difference(found, in_front).area < 0.5 * found.area
        scored += score_arrangement(t, towel.meta()) is True
    assert scored >= 3  # a visible-area match called each of them wrong


def test_a_fold_read_as_the_upper_side_is_right_only_in_the_report_s_reading():
    from dataclasses import replace

    from garment_perception.bench.towel import score_topology
    from garment_perception.towel.indicators import SIDE_AT_GRASP, UPPER

    for seed in range(60):
        towel = layered_towel(np.random.default_rng([9, seed]), folds=1)
        t = analyse_edge_graph(without_kinds(towel.graph)).topology
        names = side_names(towel.meta())
        row = score_topology(t, towel.graph, names)
        folds_at_g = [c for c in t.chains_at_grasp
                      if {towel.graph.edge(e).kind for e in c.edges} == {"fold"}]
        if row["strict_correct"] and folds_at_g:
            break
    else:
        pytest.fail("no folded towel read right with a fold at the grasp point")
    assert row["edges_correct"]

    def read_as(name):
        sides = {**t.best.edge_sides, **{e: name for e in folds_at_g[0].edges}}
        best = replace(t.best, edge_sides=sides)
        return score_topology(replace(t, configurations=(best, *t.configurations[1:])),
                              towel.graph, names)

    as_upper, as_side = read_as(UPPER), read_as(SIDE_AT_GRASP)
    assert not as_upper["strict_correct"] and as_upper["edges_correct"]
    assert not as_side["strict_correct"] and not as_side["edges_correct"]


# --- depth images of the layered towels ---------------------------------------------

def _true_outline(towel):
    import shapely

    return shapely.union_all([shapely.Polygon(p["polygon_px"]) for p in towel.pieces])


@pytest.mark.parametrize("seed", range(3))
def test_a_rendered_towel_shows_its_layers_gap_by_gap_and_its_outline(seed):
    from garment_perception.sim.layered import render_layered_towel

    towel = layered_towel(np.random.default_rng([8, seed]), folds=2)
    rendering, corners = render_layered_towel(towel, gap=0.02)
    z = rendering.depth[np.isfinite(rendering.depth)]
    # each layer its own plane, 2 cm behind the one in front (front: f / 400 px per m)
    steps = np.unique(np.round((z - 570.3 / 400) / 0.02, 3))
    assert set(steps) <= set(np.arange(towel.layers, dtype=float)) and 0.0 in steps
    # the pixels it covers are the layers' outline (pixel centres inside it)
    area = _true_outline(towel).area
    assert abs(rendering.mask.sum() - area) < 0.02 * area
    assert sorted(corners) == ["corner_u0v0", "corner_u0v1", "corner_u1v0", "corner_u1v1"]
    for c in corners.values():  # the 3D point projects onto its pixel
        x, y, w = np.asarray([[570.3, 0, 319.5], [0, 570.3, 239.5], [0, 0, 1]]) @ c["xyz"]
        assert np.allclose([x / w, y / w], c["pixel"], atol=1e-6)
    held = corners["corner_u{:d}v{:d}".format(*map(int, towel.held))]
    assert np.allclose(held["pixel"], towel.graph.grasp_pixel, atol=1e-6)


def test_a_corner_under_a_flap_is_not_visible():
    from garment_perception.sim.layered import render_layered_towel

    hidden = 0
    for seed in range(20):
        towel = layered_towel(np.random.default_rng([9, seed]), folds=2)
        _, corners = render_layered_towel(towel)
        ends = np.vstack([e.ends for e in towel.graph.edges])
        for c in corners.values():
            if c["visible"]:  # a corner seen is where visible edges end
                assert np.hypot(*(ends - c["pixel"]).T).min() < 1.0
            hidden += not c["visible"]
    assert hidden > 0  # and some corner was folded under a flap


def test_layered_towels_with_depth_are_the_same_towels_and_score_from_depth(tmp_path):
    write_layered_towels(tmp_path / "graphs", 3, seed=4)
    write_layered_towels(tmp_path / "depth", 3, seed=4, layer_gap=0.03)
    for k in range(3):
        a, b = (tmp_path / f / f"{k:04d}" for f in ("graphs", "depth"))
        assert (a / "edge_graph.json").read_text() == (b / "edge_graph.json").read_text()
        assert all((b / f).is_file() for f in ("depth_mm.png", "depth_noisy_mm.png", "mask.png",
                                                "viz.png"))
        meta = json.loads((b / "meta.json").read_text())
        assert meta["params"]["layer_gap"] == 0.03 and "landmarks" in meta
    for noisy in (False, True):
        r = run_towel_benchmark(tmp_path / "depth", noisy=noisy)
        assert r["n"] == 3 and not r["failures"]
        assert r["grasp_success_rate"] is not None and "configuration_correct" in r
    with pytest.raises(ValueError, match="layer_gap"):
        write_layered_towels(tmp_path / "bad", 1, layer_gap=0.0)
    from garment_perception.sim.layered import render_layered_towel

    with pytest.raises(ValueError, match="gap"):
        render_layered_towel(layered_towel(np.random.default_rng(0)), gap=-1.0)


def test_the_cli_renders_layered_towels_with_a_layer_gap(tmp_path):
    r = CliRunner().invoke(app, ["simulate", "dataset", "--kind", "towel-layered", "--n",
                                 "2", "--seed", "2", "--layer-gap", "0.02", "--out",
                                 str(tmp_path)])
    assert r.exit_code == 0, r.output
    assert "layers 2 cm apart" in " ".join(r.output.split())
    assert (tmp_path / "0001" / "depth_mm.png").is_file()
    out = tmp_path / "r.json"
    r = CliRunner().invoke(app, ["bench", "towel", "--data", str(tmp_path), "--repeat", "1",
                                 "--fold-model-folds", "1", "--json", str(out)])
    assert r.exit_code == 0, r.output
    result = json.loads(out.read_text())
    assert result["fold_model_folds"] == 1 and result["grasp_success_rate"] is not None
    r = CliRunner().invoke(app, ["simulate", "dataset", "--kind", "folded", "--n", "1",
                                 "--layer-gap", "0.02", "--out", str(tmp_path / "no")])
    assert r.exit_code == 1 and "--layer-gap is for --kind towel-layered" in r.output
    assert not (tmp_path / "no").exists()


def test_a_towel_seen_from_farther_is_the_same_towel_smaller_about_the_grasp_pixel():
    from garment_perception.sim.layered import render_layered_towel

    towel = layered_towel(np.random.default_rng([8, 1]), folds=2)
    native = 570.3 / 400
    far = towel.at_distance(2 * native)
    assert far.px_per_m == pytest.approx(200.0)
    assert np.allclose(far.at_distance(native).graph.edges[0].polyline,
                       towel.graph.edges[0].polyline)
    g = towel.graph.grasp_pixel
    for a, b in zip(towel.graph.edges, far.graph.edges, strict=True):  # half as far from G
        assert np.allclose(b.polyline - g, (a.polyline - g) / 2)
    rendering, corners = render_layered_towel(far, gap=0.02)
    z = rendering.depth[np.isfinite(rendering.depth)]
    assert z.min() == pytest.approx(2 * native)  # the front layer, twice as far
    near, _ = render_layered_towel(towel, gap=0.02)
    assert abs(rendering.mask.sum() - near.mask.sum() / 4) < 0.03 * near.mask.sum() / 4
    held = corners["corner_u{:d}v{:d}".format(*map(int, towel.held))]
    assert np.allclose(held["pixel"], g, atol=1e-6)
    with pytest.raises(ValueError, match="positive"):
        towel.at_distance(0.0)


def test_the_cli_writes_layered_towels_seen_from_a_distance(tmp_path):
    r = CliRunner().invoke(app, ["simulate", "dataset", "--kind", "towel-layered", "--n",
                                 "1", "--seed", "2", "--layer-gap", "0.02", "--distance",
                                 "2.0", "--out", str(tmp_path)])
    assert r.exit_code == 0, r.output
    assert "seen from 2 m" in " ".join(r.output.split())
    meta = json.loads((tmp_path / "0000" / "meta.json").read_text())
    assert meta["params"]["px_per_m"] == pytest.approx(570.3 / 2.0)
    assert min(c["xyz"][2] for c in meta["landmarks"].values()) == pytest.approx(2.0)
    for given, recorded in ((None, 4.0), ("0", None), ("3", 3.0)):
        out = tmp_path / f"r{given}.json"
        r = CliRunner().invoke(app, ["bench", "towel", "--data", str(tmp_path), "--noisy",
                                     "--repeat", "1", "--json", str(out)]
                               + ([] if given is None else ["--jump-sigmas", given]))
        assert r.exit_code == 0, r.output
        result = json.loads(out.read_text())
        assert result["jump_sigmas"] == recorded
        assert result["per_towel"][0]["depth_noise_mm"] > 5  # 2 m away, through the noise
        raised = result["per_towel"][0]["edge_jump_cm"] > 1.5
        assert result["jump_raised"] == raised and (given == "0") != raised
        assert ("raised the depth step for an edge on 1 of 1 frames"
                in " ".join(r.output.split())) == raised
    r = CliRunner().invoke(app, ["simulate", "dataset", "--kind", "folded", "--n", "1",
                                 "--distance", "2.0", "--out", str(tmp_path / "no")])
    assert r.exit_code == 1 and "--distance is for --kind towel-layered" in r.output
