import json

import cv2
import numpy as np
import pytest

from garment_perception.sim import rectangle_mesh
from garment_perception.sim.camera import XTION_K, Camera
from garment_perception.sim.edge_graph import GRAPH_FORMAT, towel_edge_graph
from garment_perception.sim.sample import landmark_table, render_scene, write_sample
from garment_perception.sim.scene import Scene

from tests.sim.scenes import folded_towel


def test_flat_towel_graph_is_its_four_hems():
    scene = folded_towel(flat=True)
    graph = towel_edge_graph(scene, render_scene(scene))
    assert graph["format"] == GRAPH_FORMAT
    assert sorted(e["side"] for e in graph["edges"]) == ["u0", "u1", "v0", "v1"]
    assert all(e["kind"] == "hem" for e in graph["edges"])
    corners, _ = scene.camera.project(scene.vertices[list(scene.landmarks.values())])
    junctions = np.array([j["xy"] for j in graph["junctions"]])
    assert len(junctions) == 4 and all(j["degree"] == 2 for j in graph["junctions"])
    gap = np.linalg.norm(corners[:, None] - junctions[None], axis=2).min(axis=1)
    assert gap.max() < 1.0  # pixels


def test_folded_towel_graph_has_the_fold_where_it_was_made():
    scene = folded_towel(fold_x=0.1)
    graph = towel_edge_graph(scene, render_scene(scene))
    folds = [e for e in graph["edges"] if e["kind"] == "fold"]
    assert len(folds) == 1
    line = np.array(folds[0]["polyline"])
    ends, _ = scene.camera.project(np.array([[0.1, -0.15, 1.0], [0.1, 0.15, 1.0]]))
    assert np.allclose(sorted(line[[0, -1]].tolist()), sorted(ends.tolist()), atol=1.5)
    # the flap's free hem (u = 1) lies in front, at x = 0
    u1 = [e for e in graph["edges"] if e["side"] == "u1"]
    assert len(u1) == 1
    x_u1 = np.array(u1[0]["polyline"])[:, 0]
    assert np.allclose(x_u1, scene.camera.project(np.array([[0.0, 0.0, 0.99]]))[0][0, 0], atol=1)
    # the fold ends meet the hems: junctions of degree 3 (fold, hem below, hem in front)
    # the fold ends meet the flap's hems in front; the hems of the layer behind run on
    # under the flap, hidden (the camera sees the flap's triangles there)
    fold_ends = [j for j in graph["junctions"] if folds[0]["id"] in j["edges"]]
    assert len(fold_ends) == 2 and all(j["degree"] == 2 for j in fold_ends)
    hidden = np.array([p for e in graph["edges"] if e["side"] in ("v0", "v1")
                       for p in e["polyline"]])
    assert not np.any((hidden[:, 0] > 325) & (hidden[:, 0] < 370)
                      & (np.abs(hidden[:, 1] - 154) < 0.5))


def test_a_fold_on_the_silhouette_seen_edge_on_is_traced():
    # a towel wrapped 110 degrees either way round a post: its left and right outlines
    # are where the cloth turns away, seen at a grazing angle (next to them the same
    # cloth is centimetres nearer, which a depth test would read as an occluder)
    rest, tri, uv = rectangle_mesh(0.5, 0.3, nx=24, ny=6)
    a = (uv[:, 0] - 0.5) * np.radians(220)
    v = np.c_[0.08 * np.sin(a), rest[:, 1] - 0.15, 1.0 - 0.08 * np.cos(a)]
    scene = Scene(scenario="towel-corner", garment="towel", vertices=v, rest=rest,
                  triangles=tri, uv=uv, panel=np.zeros(len(tri), np.int8),
                  camera=Camera(XTION_K.copy(), np.eye(4)), landmarks={}, grippers={},
                  params={"seed": 0})
    graph = towel_edge_graph(scene, render_scene(scene))
    folds = [e for e in graph["edges"] if e["kind"] == "fold"]
    assert len(folds) == 2 and all(e["length_px"] > 150 for e in folds)
    outline_x, _ = scene.camera.project(np.array([[-0.08, 0, 1.0], [0.08, 0, 1.0]]))
    xs = sorted(np.mean(np.array(e["polyline"])[:, 0]) for e in folds)
    assert np.allclose(xs, outline_x[:, 0], atol=1.5)


def test_landmarks_know_what_is_hidden():
    scene = folded_towel(fold_x=-0.05)  # the flap reaches past the left edge, in front
    table = landmark_table(scene, render_scene(scene))
    assert table["corner_u1v0"]["visible"] and table["corner_u1v1"]["visible"]
    assert not table["corner_u0v0"]["visible"] and not table["corner_u0v1"]["visible"]
    hidden = folded_towel(fold_x=0.1)
    # corner u1 now lies at x = 0, in front: visible; nothing is occluded at the u0 corners
    assert all(v["visible"] for v in landmark_table(hidden, render_scene(hidden)).values())


def test_write_sample_writes_every_file_with_exact_ground_truth(tmp_path):
    scene = folded_towel(fold_x=0.1)
    meta = write_sample(scene, tmp_path, noise_seed=3)
    for name in ("depth_mm.png", "depth_noisy_mm.png", "rgb.png", "mask.png", "gt.npz",
                 "meta.json", "viz.png", "edge_graph.json"):
        assert (tmp_path / name).is_file(), name
    depth = cv2.imread(str(tmp_path / "depth_mm.png"), cv2.IMREAD_UNCHANGED)
    assert depth.dtype == np.uint16
    gt = np.load(tmp_path / "gt.npz")
    mask = cv2.imread(str(tmp_path / "mask.png"), cv2.IMREAD_GRAYSCALE) > 0
    np.testing.assert_array_equal(mask, gt["triangle"] >= 0)
    np.testing.assert_array_equal(depth > 0, mask)
    assert set(np.unique(gt["layers"][mask])) == {1, 2}  # the flap doubles the cloth
    front_depth = depth[gt["layers"] == 2]  # the flap, 1 cm in front; it slopes to the fold
    assert np.median(front_depth) == 990 and front_depth.max() <= 1000
    # a pixel's pattern point maps back to the pixel through the mesh
    y, x = 240, 300
    u, v = gt["uv"][y, x]
    assert gt["layers"][y, x] == 1 and 0 <= u <= 1
    meta2 = json.loads((tmp_path / "meta.json").read_text())
    assert meta2["landmarks"].keys() == meta["landmarks"].keys()
    assert meta2["camera"]["K"][0][0] == pytest.approx(570.3)


def test_write_sample_is_deterministic(tmp_path):
    scene = folded_towel()
    write_sample(scene, tmp_path / "a", noise_seed=1)
    write_sample(scene, tmp_path / "b", noise_seed=1)
    for name in ("depth_mm.png", "depth_noisy_mm.png", "rgb.png"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()


def test_retracing_a_sample_gives_its_graph_again(tmp_path):
    from garment_perception.errors import GarmentPerceptionError
    from garment_perception.sim.sample import retrace_sample

    write_sample(folded_towel(fold_x=0.1), tmp_path / "towel", noise_seed=3)
    written = json.loads((tmp_path / "towel" / "edge_graph.json").read_text())
    meta = json.loads((tmp_path / "towel" / "meta.json").read_text())
    assert json.loads(json.dumps(retrace_sample(tmp_path / "towel"))) == written
    assert json.loads((tmp_path / "towel" / "meta.json").read_text()) == meta
    with pytest.raises(GarmentPerceptionError, match="not a towel sample"):
        retrace_sample(tmp_path)


def test_garment_simulate_retrace_rewrites_a_dataset_and_refuses_other_folders(tmp_path):
    import shutil

    from typer.testing import CliRunner

    from garment_perception.cli.main import app

    from tests.cli_checks import one_line_error

    write_sample(folded_towel(fold_x=0.1), tmp_path / "set" / "0000", noise_seed=3)
    graph = tmp_path / "set" / "0000" / "edge_graph.json"
    written = graph.read_text()
    graph.write_text(written.replace('"kind": "fold"', '"kind": "hem"'))
    shutil.copytree(tmp_path / "set" / "0000", tmp_path / "set" / "0001")
    runner = CliRunner()
    result = runner.invoke(app, ["simulate", "retrace", str(tmp_path / "set")])
    assert result.exit_code == 0 and "retraced 2 of 2" in result.output
    assert json.loads(graph.read_text()) == json.loads(written)
    (tmp_path / "empty").mkdir()
    assert "no towel samples" in one_line_error(
        runner.invoke(app, ["simulate", "retrace", str(tmp_path / "empty")]))


def test_reshooting_a_sample_moves_the_camera_along_its_line_of_sight(tmp_path):
    from garment_perception.errors import GarmentPerceptionError
    from garment_perception.sim.sample import reshoot_sample

    write_sample(folded_towel(fold_x=0.1), tmp_path / "towel", noise_seed=3)
    reshoot_sample(tmp_path / "towel", tmp_path / "same", back=0.0, noise_seed=3)
    for name in ("depth_mm.png", "depth_noisy_mm.png", "mask.png", "edge_graph.json"):
        assert (tmp_path / "same" / name).read_bytes() == \
            (tmp_path / "towel" / name).read_bytes()
    meta = reshoot_sample(tmp_path / "towel", tmp_path / "far", back=0.5)
    before = json.loads((tmp_path / "towel" / "meta.json").read_text())
    held = next(iter(before["grippers"].values()))
    moved = next(iter(meta["grippers"].values()))
    assert np.allclose(moved["pixel"], held["pixel"], atol=1e-6)  # on the line of sight
    cam = np.asarray(before["camera"]["camera_from_world"])
    at = cam[:3, :3] @ np.asarray(held["xyz"]) + cam[:3, 3]
    cam = np.asarray(meta["camera"]["camera_from_world"])
    assert np.linalg.norm(cam[:3, :3] @ np.asarray(held["xyz"]) + cam[:3, 3]) == \
        pytest.approx(np.linalg.norm(at) + 0.5)
    far = cv2.imread(str(tmp_path / "far" / "mask.png"), cv2.IMREAD_UNCHANGED) > 0
    near = cv2.imread(str(tmp_path / "towel" / "mask.png"), cv2.IMREAD_UNCHANGED) > 0
    assert far.sum() < near.sum()
    gt = np.load(tmp_path / "far" / "gt.npz")
    assert np.array_equal(np.isfinite(gt["depth"]), far)
    meta = reshoot_sample(tmp_path / "towel", tmp_path / "above", rise=0.4)
    above = next(iter(meta["grippers"].values()))
    assert above["pixel"][1] == pytest.approx(held["pixel"][1], abs=1e-6)  # the same row
    cam = np.asarray(meta["camera"]["camera_from_world"])
    assert np.linalg.norm(cam[:3, :3].T @ -cam[:3, 3]
                          - np.linalg.inv(np.asarray(before["camera"]["camera_from_world"]))[:3, 3]
                          - [0.0, 0.0, 0.4]) < 1e-9  # from 0.4 m higher
    with pytest.raises(GarmentPerceptionError, match="behind"):
        reshoot_sample(tmp_path / "towel", tmp_path / "x", back=-5.0)


def test_garment_simulate_reshoot_writes_a_set_seen_from_farther(tmp_path):
    from typer.testing import CliRunner

    from garment_perception.cli.main import app

    from tests.cli_checks import one_line_error

    write_sample(folded_towel(fold_x=0.1), tmp_path / "set" / "0000", noise_seed=3)
    runner = CliRunner()
    result = runner.invoke(app, ["simulate", "reshoot", str(tmp_path / "set"), "--out",
                                 str(tmp_path / "far"), "--back", "0.4"])
    assert result.exit_code == 0 and "wrote 1 of 1" in result.output
    meta = json.loads((tmp_path / "far" / "0000" / "meta.json").read_text())
    assert meta["reshot_back_m"] == 0.4
    (tmp_path / "empty").mkdir()
    assert "no towel samples" in one_line_error(runner.invoke(
        app, ["simulate", "reshoot", str(tmp_path / "empty"), "--out", str(tmp_path / "x"),
              "--back", "0.4"]))
