import json
from pathlib import Path

import cv2
import numpy as np
import pytest
from typer.testing import CliRunner

from garment_perception.cli.main import app
from garment_perception.errors import BadImageError, GarmentPerceptionError, InvalidDepthError
from garment_perception.towel import analyse_edge_graph, analyse_towel, read_edge_graph
from garment_perception.towel.junctions import _graph_from_polylines

from tests.cli_checks import one_line_error

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures" / "sim"
K = [[300.0, 0, 160], [0, 300.0, 120], [0, 0, 1]]
CORNERS = np.array([[160, 20], [90, 100], [170, 220], [250, 150]], np.int32)
runner = CliRunner()


def _flat_towel(corners=CORNERS, shape=(240, 320), mm=1000):
    return cv2.fillPoly(np.zeros(shape, np.uint16), [corners], mm)


def test_a_flat_towel_s_neighbouring_corners_are_proposed_in_3d():
    a = analyse_towel(_flat_towel(), K, (160, 20))
    got = sorted(np.round(p.pixel, -1).tolist() for p in a.proposals)
    assert got == [[90.0, 100.0], [250.0, 150.0]]
    first = a.proposals[0]
    assert first.kind == "corner" and first.action == "grasp"
    # back-projected at 1 m: x = (u - cx) / fx
    assert first.point[2] == pytest.approx(1.0)
    assert first.point[0] == pytest.approx((first.pixel[0] - 160) / 300, abs=1e-6)
    assert set(a.seconds) >= {"edge_pixels", "hough", "topology_and_grasps", "total"}
    json.dumps(a.to_dict())  # JSON-ready


def test_the_grasp_point_defaults_to_the_top_of_the_towel():
    a = analyse_towel(_flat_towel(), K)
    assert np.allclose(a.corners[0].pixel, [160, 20], atol=3)


def _with_arm(depth, grasp=(160, 20), mm=1000):
    """Draw a gripper and an arm at the towel's depth, rising from the grasp point."""
    depth = depth.copy()
    x, y = grasp
    depth[max(0, y - 60):y + 4, x - 8:x + 8] = mm          # gripper, over the corner
    depth[:max(0, y - 50), x - 8:x + 60] = mm - 20          # arm, off to the right
    return depth


def test_the_gripper_and_arm_above_the_grasp_point_give_no_corner_to_grasp():
    towel = _flat_towel(np.array([[160, 70], [90, 150], [170, 235], [250, 180]], np.int32))
    alone = analyse_towel(towel, K, (160, 70))
    held = analyse_towel(_with_arm(towel, (160, 70)), K, (160, 70))
    assert held.detection.mask[:50].any()  # the arm is at the towel's depth
    assert all(c.pixel[1] > 70 for c in held.corners[2:])
    assert [np.round(p.pixel, -1).tolist() for p in held.proposals] == \
        [np.round(p.pixel, -1).tolist() for p in alone.proposals]


def test_a_wall_close_behind_the_towel_is_not_the_towel():
    towel = _flat_towel()
    walled = np.where(towel > 0, towel, 1100).astype(np.uint16)  # 10 cm behind
    alone = analyse_towel(towel, K, (160, 20))
    a = analyse_towel(walled, K, (160, 20))
    assert (a.detection.mask == alone.detection.mask).all()
    assert [np.round(p.pixel).tolist() for p in a.proposals] == \
        [np.round(p.pixel).tolist() for p in alone.proposals]


def test_a_grasp_point_guessed_on_the_image_border_is_warned_about():
    a = analyse_towel(_with_arm(_flat_towel()), K)
    assert any("give the grasp pixel" in w for w in a.warnings)
    assert not any("give the grasp pixel" in w
                   for w in analyse_towel(_flat_towel(), K).warnings)


def test_no_towel_in_view_is_a_clear_error():
    with pytest.raises(InvalidDepthError, match="no valid pixel"):
        analyse_towel(np.zeros((240, 320), np.uint16))
    with pytest.raises(InvalidDepthError, match="2-D"):
        analyse_towel(np.ones((4, 4, 3), np.float32))


def test_depth_in_other_units_than_millimetres_is_warned_about():
    assert not any("millimetres" in w for w in analyse_towel(_flat_towel(), K, (160, 20)).warnings)
    tenths = analyse_towel(_flat_towel(mm=14000), K, (160, 20))  # 1.4 m in 0.1 mm units
    assert any("14 m away" in w and "millimetres" in w for w in tenths.warnings)


def test_a_towel_cut_by_the_border_is_analysed_with_a_warning():
    corners = np.array([[160, 20], [-40, 120], [170, 230], [250, 150]], np.int32)
    a = analyse_towel(_flat_towel(corners), K, (160, 20))
    assert any("cut by the image border (left)" in w for w in a.warnings)


def test_depth_full_of_holes_gives_an_answer_or_a_library_error():
    rng = np.random.default_rng(0)
    for share in (0.3, 0.7, 0.95):
        depth = _flat_towel().astype(np.float32) / 1000
        depth[rng.random(depth.shape) < share] = np.nan
        try:
            a = analyse_towel(depth, K, (160, 20))
        except GarmentPerceptionError as exc:
            assert str(exc)
        else:
            assert a.topology.configurations


@pytest.mark.parametrize("share", [0.2, 0.3, 0.4])
def test_a_towel_riddled_with_lost_pixels_is_still_read(share):
    # dark or glossy cloth: the sensor loses pixels all over it, not only at jumps
    depth = _flat_towel().astype(np.float32) / 1000
    depth[np.random.default_rng(0).random(depth.shape) < share] = np.nan
    a = analyse_towel(depth, K, (160, 20))
    nearest = min(np.hypot(*(a.proposals[0].pixel - c)) for c in ([250, 150], [90, 100]))
    assert nearest < 15


@pytest.mark.parametrize("side", [3, 5, 8])
def test_a_speck_too_small_for_edges_is_a_library_error(side):
    depth = np.zeros((240, 320), np.uint16)
    depth[100:100 + side, 100:100 + side] = 1000
    with pytest.raises(GarmentPerceptionError) as caught:
        analyse_towel(depth, K, (101, 100))
    assert "no valid pixel" not in str(caught.value)  # the image has valid pixels
    if side >= 5:  # one that survives the mask's clean-up shows no edge to read
        assert "no edges" in str(caught.value)


def test_speckle_everywhere_is_a_library_error():
    depth = np.random.default_rng(1).uniform(500, 3000, (240, 320)).astype(np.uint16)
    for grasp in (None, (160, 20)):
        with pytest.raises(GarmentPerceptionError):
            analyse_towel(depth, K, grasp)


def _corrupted(depth, kind, rng):
    """The simulated towel's depth damaged in one of eight ways a camera or a caller can."""
    d = depth.astype(np.float32) / 1000
    if kind == 0:  # holes, up to all of it
        d[rng.random(d.shape) < rng.random()] = np.nan
    elif kind == 1:  # cut to any size
        d = d[: rng.integers(1, d.shape[0]), : rng.integers(1, d.shape[1])]
    elif kind == 2:  # flying pixels over half of it
        d = np.where(rng.random(d.shape) < 0.5, d, rng.uniform(0.3, 3, d.shape))
    elif kind == 3:  # a flat wall
        d = np.full(d.shape, 1.0, np.float32)
    elif kind == 4:  # upside down
        d = d[::-1].copy()
    elif kind == 5:  # a band of no return from the left
        d[:, : rng.integers(0, d.shape[1])] = np.nan
    elif kind == 6:  # millimetres with dropped pixels
        d = np.nan_to_num(d * 1000).astype(np.uint16)
        d[rng.random(d.shape) < 0.3] = 0
    else:  # one valid pixel in a small image
        d = np.zeros((rng.integers(1, 50), rng.integers(1, 50)), np.float32)
        d[rng.integers(0, d.shape[0]), rng.integers(0, d.shape[1])] = 1.0
    return d.astype(np.float32) if d.dtype != np.uint16 else d


def test_a_damaged_depth_image_gives_an_answer_or_a_library_error_never_a_crash():
    from garment_perception.imaging import read_image

    depth = read_image(FIXTURES / "towel-corner-0000" / "depth_mm.png")
    rng = np.random.default_rng(0)
    for i in range(64):
        d = _corrupted(depth, i % 8, rng)
        grasp = None if i % 3 == 0 else (rng.uniform(0, d.shape[1]), rng.uniform(0, d.shape[0]))
        up = rng.normal(size=3) if i % 4 == 0 else None
        try:
            a = analyse_towel(d, K if i % 2 else None, grasp, up=up)
        except GarmentPerceptionError as exc:
            assert str(exc)
        else:
            assert a.proposals


def test_a_graph_without_layers_is_read_from_its_chains_and_says_so():
    G = [100, 0]
    g = _graph_from_polylines([np.array(s, float) for s in
                               ([G, [40, 90]], [G, [170, 120]])], 2.0, G)
    a = analyse_edge_graph(g)
    assert not a.topology.layers
    assert any("no triangular or quadrangular layer" in w for w in a.warnings)


@pytest.mark.parametrize("sample", sorted(p.name for p in FIXTURES.glob("towel-*")))
def test_simulated_towels_are_read_from_their_graph_and_their_depth(sample):
    from garment_perception.bench.towel import score_towel
    from garment_perception.imaging import read_image
    from garment_perception.imaging.depth import depth_to_metres

    folder = FIXTURES / sample
    meta = json.loads((folder / "meta.json").read_text())
    truth = read_edge_graph(folder / "edge_graph.json")
    depth = depth_to_metres(read_image(folder / "depth_mm.png"))
    for a in (analyse_edge_graph(truth, depth=depth, K=meta["camera"]["K"]),
              analyse_towel(depth, meta["camera"]["K"], truth.grasp_pixel)):
        row = score_towel(a, truth, meta, depth)
        assert isinstance(row["topology_correct"], bool) and a.proposals


def test_a_towel_whose_opposite_corner_is_folded_up_is_told_apart():
    from garment_perception.bench.towel import lowest_is_opposite_corner

    def read(sample):
        folder = FIXTURES / sample
        return (json.loads((folder / "meta.json").read_text()),
                read_edge_graph(folder / "edge_graph.json"))

    meta, truth = read("towel-corner-0000")
    assert lowest_is_opposite_corner(meta, truth)
    opposite = next(m for m in meta["landmarks"].values() if m["uv"] == [1.0, 0.0])
    opposite["visible"] = False
    assert not lowest_is_opposite_corner(meta, truth)
    # regrasped by its lowest point, this towel hangs with that corner 17 px above
    # the lowest point of its visible edges
    assert not lowest_is_opposite_corner(*read("towel-regrasp-0003"))


def test_cli_towel_prints_json_and_writes_the_picture(tmp_path):
    depth = tmp_path / "towel.png"
    cv2.imwrite(str(depth), _flat_towel())
    (tmp_path / "K.json").write_text(json.dumps({"K": K}))
    r = runner.invoke(app, ["towel", str(depth), "--intrinsics", str(tmp_path / "K.json"),
                            "--grasp", "160,20", "--json", "--out",
                            str(tmp_path / "t.png")])
    assert r.exit_code == 0, r.output
    result = json.loads(r.output)
    assert result["proposals"][0]["point_m"] is not None
    assert cv2.imread(str(tmp_path / "t.png")).shape[1] > 2 * 320
    r = runner.invoke(app, ["towel", str(depth)])
    assert r.exit_code == 0 and "grasp: corner at" in r.output


def test_the_picture_grows_below_a_short_image_to_hold_its_text():
    from garment_perception.draw import draw_towel

    corners = np.array([[160, 10], [60, 60], [180, 115], [280, 70]], np.int32)
    depth = _flat_towel(corners, shape=(120, 320))
    picture = draw_towel(depth, analyse_towel(depth, K, (160, 10)))
    assert picture.shape[0] > 120 and picture.shape[1] > 2 * 320
    assert not picture[120:, :640].any()  # the depth panels padded with black


@pytest.mark.parametrize("degrees", [30, -45])
def test_a_rolled_camera_is_read_upright_when_up_is_given(degrees):
    a = np.radians(degrees)
    R2 = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    centre = np.array(K)[:2, 2]
    A = np.hstack([R2, (centre - R2 @ centre)[:, None]])  # the rolled camera's pixels
    level = _flat_towel(np.array([[160, 40], [100, 110], [165, 200], [230, 140]], np.int32))
    rolled = cv2.warpAffine(level, A, (320, 240), flags=cv2.INTER_NEAREST)
    up = np.array([np.sin(a), -np.cos(a), 0.0])  # (0, -1, 0) turned by the roll
    grasp = R2 @ ([160, 40] - centre) + centre
    upright = analyse_towel(level, K, (160, 40))
    got = analyse_towel(rolled, K, grasp, up=up)
    want = [R2 @ (p.pixel - centre) + centre for p in upright.proposals]
    assert len(got.proposals) == len(want)
    for p, w, q in zip(got.proposals, want, upright.proposals, strict=True):
        assert np.hypot(*(p.pixel - w)) < 4
        R = np.eye(3)
        R[:2, :2] = R2
        assert np.linalg.norm(p.point - R @ q.point) < 0.01  # in the rolled camera's frame
    assert got.detection.mask.shape == rolled.shape
    with pytest.raises(BadImageError, match="up must be a 3-vector"):
        analyse_towel(rolled, K, grasp, up=(0, 0, 1))


@pytest.mark.parametrize("grasp, message", [
    ((np.nan, 3), "two finite numbers"), ((1, 2, 3), "two finite numbers"),
    ((1000, 10), "outside the 320 x 240 image"), ((-5, 10), "outside")])
def test_a_bad_grasp_pixel_is_a_clear_error(grasp, message):
    with pytest.raises(BadImageError, match=message):
        analyse_towel(_flat_towel(), K, grasp)


def test_cli_towel_bad_input_is_one_line(tmp_path):
    depth = tmp_path / "towel.png"
    cv2.imwrite(str(depth), _flat_towel())
    assert "--grasp takes X,Y" in one_line_error(
        runner.invoke(app, ["towel", str(depth), "--grasp", "12"]))
    assert "--up takes X,Y,Z" in one_line_error(
        runner.invoke(app, ["towel", str(depth), "--up", "0,-1"]))
    cv2.imwrite(str(depth), np.zeros((50, 50), np.uint16))
    assert "no valid pixel" in one_line_error(runner.invoke(app, ["towel", str(depth)]))
    (tmp_path / "g.json").write_text("{}")
    one_line_error(runner.invoke(app, ["towel", str(tmp_path / "g.json"), "--from-graph"]))


def test_cli_towel_reads_a_json_file_as_an_edge_graph(tmp_path):
    graph = FIXTURES / "towel-corner-0000" / "edge_graph.json"
    r = runner.invoke(app, ["towel", str(graph), "--json"])  # no --from-graph needed
    assert r.exit_code == 0, r.output
    assert json.loads(r.output)["topology"]["configurations"]
    assert "--mask and --up are for a depth image" in one_line_error(
        runner.invoke(app, ["towel", str(graph), "--up", "0,-1,0"]))


def test_cli_towel_reads_a_mask_and_refuses_a_wrong_one(tmp_path):
    depth, mask = tmp_path / "towel.png", tmp_path / "mask.png"
    arm = _with_arm(_flat_towel())
    cv2.imwrite(str(depth), arm)
    cv2.imwrite(str(mask), (_flat_towel() > 0).astype(np.uint8) * 255)
    r = runner.invoke(app, ["towel", str(depth), "--mask", str(mask), "--json"])
    assert r.exit_code == 0, r.output
    assert not json.loads(r.output)["warnings"]  # the arm is not in the mask
    r = runner.invoke(app, ["towel", str(depth), "--json"])
    assert any("give the grasp pixel" in w for w in json.loads(r.output)["warnings"])
    cv2.imwrite(str(mask), np.zeros((10, 10), np.uint8))
    assert "not the depth's shape" in one_line_error(
        runner.invoke(app, ["towel", str(depth), "--mask", str(mask)]))
    assert "--mask and --up are for a depth image" in one_line_error(
        runner.invoke(app, ["towel", str(depth), "--mask", str(mask), "--from-graph"]))


@pytest.mark.parametrize("kinds", [[], ["--with-kinds"]])
def test_bench_towel_from_graphs_writes_the_issue_s_keys(tmp_path, kinds):
    out = tmp_path / "b.json"
    r = runner.invoke(app, ["bench", "towel", "--data", str(FIXTURES), "--from-graph",
                            *kinds, "--json", str(out)])
    assert r.exit_code == 0, r.output
    b = json.loads(out.read_text())
    assert {"n", "topology_correct", "ties", "corner_error_px", "grasp_success_rate",
            "ms_per_frame", "grasp_any_rate", "neighbour_visible_rate"} <= set(b)
    assert b["with_kinds"] == bool(kinds)
    assert b["grasp_success_rate"] <= b["grasp_any_rate"]
    assert b["n"] == len(list(FIXTURES.glob("towel-*"))) - len(
        [s for s in b["skipped"] if s["reason"] == "not held by a corner"])


def test_bench_towel_times_each_frame_by_its_fastest_pass_beside_an_opencv_baseline():
    from garment_perception.bench.towel import run_towel_benchmark

    once = run_towel_benchmark(FIXTURES)
    twice = run_towel_benchmark(FIXTURES, repeat=2)
    timed = ("ms", "ratio_to_baseline")

    def answers(run):
        return [{k: v for k, v in row.items() if k not in timed} for row in run["per_towel"]]

    assert answers(once) == answers(twice)  # the answers do not change
    assert all(row["ms"] > 0 and row["ratio_to_baseline"] > 0 for row in twice["per_towel"])
    assert twice["repeat"] == 2 and twice["baseline_ms_per_frame"] > 0
    assert 0 < twice["ratio_to_baseline"] <= twice["ratio_to_baseline_p95"] \
        <= twice["ratio_to_baseline_max"]
    graphs = run_towel_benchmark(FIXTURES, from_graph=True)
    assert graphs["ratio_to_baseline"] is None and graphs["ratio_to_baseline_p95"] is None


def test_a_corner_of_cloth_measures_a_right_angle_in_3d_on_a_tilted_towel():
    from garment_perception.towel.graph import EdgeGraph, Junction, TowelEdge
    from garment_perception.towel.grasp import corner_angle_3d

    # a square corner, its sides at 45 degrees, on a plane turned 60 degrees about the
    # vertical: the image foreshortens the plane's x by half, so the corner looks acute
    fx, cx, cy = 500.0, 160.0, 120.0
    X = np.array([[0.0, 0.0], [0.07, 0.07], [-0.07, 0.07]])  # corner and its two sides
    cos, sin = np.cos(np.radians(60)), np.sin(np.radians(60))
    pts3 = np.array([[x * cos, y, 1.0 + x * sin] for x, y in X])
    pix = np.array([[fx * p[0] / p[2] + cx, fx * p[1] / p[2] + cy] for p in pts3])
    yy, xx = np.mgrid[0:240, 0:320].astype(np.float64)
    # depth of the tilted plane z = 1 + tan(60) x_c, x_c = (u - cx) z / fx
    depth = 1.0 / (1.0 - np.tan(np.radians(60)) * (xx - cx) / fx)
    depth[depth <= 0] = np.nan
    e0 = TowelEdge(0, np.array([pix[0], pix[1]]), (0, 1))
    e1 = TowelEdge(1, np.array([pix[0], pix[2]]), (0, 2))
    g = EdgeGraph((e0, e1), (Junction(0, pix[0], (0, 1)), Junction(1, pix[1], (0,)),
                             Junction(2, pix[2], (1,))))
    K = [[fx, 0, cx], [0, fx, cy], [0, 0, 1]]
    assert corner_angle_3d(g, g.junction(0), depth_m=depth, K=K, reach=30) == \
        pytest.approx(90.0, abs=3)
    assert corner_angle_3d(g, g.junction(0), reach=30) < 70  # in the image
    assert np.isnan(corner_angle_3d(g, g.junction(1)))  # an edge's end: no angle


def test_the_report_s_protocol_gives_edges_and_junctions_without_labels():
    from garment_perception.bench.towel import without_kinds

    g = read_edge_graph(next(FIXTURES.glob("towel-*")) / "edge_graph.json")
    assert {e.kind for e in g.edges} >= {"hem"}
    bare = without_kinds(g)
    assert {e.kind for e in bare.edges} == {None} and {e.side for e in bare.edges} == {None}
    assert [e.polyline.tolist() for e in bare.edges] == [e.polyline.tolist() for e in g.edges]


def test_a_junction_on_a_labelled_fold_is_no_corner_to_grasp():
    from dataclasses import replace

    from garment_perception.towel.graph import EdgeGraph

    G, N1, L, N2 = [160, 20], [90, 100], [170, 220], [250, 150]
    crease = [[90, 100], [60, 140]]  # a fold ending free beside the corner N1
    g = _graph_from_polylines([np.array(s, float) for s in
                               ([G, N1], [N1, L], [L, N2], [N2, G], crease)], 2.0, G)
    ends = lambda e: sorted(np.round(e.ends).astype(int).tolist())  # noqa: E731
    assert any(np.allclose(c.pixel, [60, 140]) for c in analyse_edge_graph(g).corners)
    labelled = EdgeGraph(tuple(replace(e, kind="fold") if ends(e) == sorted(crease)
                               else e for e in g.edges), g.junctions, g.grasp_pixel)
    corners = analyse_edge_graph(labelled).corners
    assert not any(np.allclose(c.pixel, [60, 140]) for c in corners)


def test_a_large_depth_image_is_read_at_the_working_resolution():
    # the same towel at twice the resolution: every second pixel is the small image, so
    # the answer is the small one's in the large image's pixels
    small = _flat_towel()
    big = np.repeat(np.repeat(small, 2, axis=0), 2, axis=1)
    K_big = np.diag([2.0, 2.0, 1.0]) @ np.asarray(K)
    a = analyse_towel(small, K, (160, 20))
    b = analyse_towel(big, K_big, (320, 40), working_width=320)
    assert [p.pixel.tolist() for p in b.proposals] == [(2 * p.pixel).tolist()
                                                        for p in a.proposals]
    assert np.allclose([p.point for p in b.proposals], [p.point for p in a.proposals])
    assert b.detection.mask.shape == big.shape
    assert np.allclose(b.topology.graph.junction(b.topology.grasp).xy,
                       2 * a.topology.graph.junction(a.topology.grasp).xy)
    with pytest.raises(InvalidDepthError):  # the mask, if given, is the input's
        analyse_towel(big, K_big, mask=np.zeros(small.shape, bool), working_width=320)


def test_edges_traced_from_depth_are_compared_to_foldings_within_three_pixels(monkeypatch):
    # traced edges lie a pixel or two off, drawn ones do not: the folding search's
    # tolerance is 3 px from depth and 2 px from a graph unless given
    from garment_perception.sim.layered import layered_towel, render_layered_towel
    from garment_perception.towel import topology as topology_module
    from garment_perception.towel.topology import TopologyParameters

    asked = []
    search = topology_module.explain_by_folds

    def recorded(*args, **options):
        asked.append(options["tolerance"])
        return search(*args, **options)

    monkeypatch.setattr(topology_module, "explain_by_folds", recorded)
    towel = layered_towel(np.random.default_rng([12, 0]), folds=0)
    rendering, _ = render_layered_towel(towel, gap=0.02)
    analyse_towel(rendering.depth, grasp_pixel=towel.graph.grasp_pixel)
    analyse_towel(rendering.depth, grasp_pixel=towel.graph.grasp_pixel,
                  params=TopologyParameters(fold_model_tolerance=2.5))
    analyse_edge_graph(towel.graph)
    assert asked == [3.0, 2.5, 2.0]


def test_a_towel_seen_from_far_is_read_above_the_sensor_s_noise_and_says_so():
    from garment_perception.sim.camera import XTION_K, structured_light_noise
    from garment_perception.sim.layered import layered_towel, render_layered_towel
    from garment_perception.towel.edges import EdgeParameters

    def first_grasp_error(towel, params=None, seed=0):
        rendering, corners = render_layered_towel(towel, gap=0.02)
        noisy = structured_light_noise(rendering.depth, XTION_K, rng=np.random.default_rng(seed))
        a = analyse_towel(noisy, XTION_K, towel.graph.grasp_pixel, edge_params=params)
        ug, vg = towel.held
        near = min(np.linalg.norm(a.proposals[0].point - np.array(c["xyz"]))
                   for c in corners.values()
                   if c["uv"] in ([1 - ug, vg], [ug, 1 - vg]) and c["visible"])
        return near, a

    fixed = EdgeParameters(jump_sigmas=None)
    misses = 0
    for seed in range(6):  # 2.6 m away the noise is ~11 mm, the disparity steps 2 cm
        towel = layered_towel(np.random.default_rng([21, seed]), folds=1).at_distance(2.6)
        error, a = first_grasp_error(towel, seed=seed)
        assert error < 0.05
        assert a.detection.jump > 0.035 and any("depth is noisy" in w for w in a.warnings)
        assert a.to_dict()["depth_noise_mm"] > 9
        misses += first_grasp_error(towel, fixed, seed=seed)[0] > 0.05
    assert misses >= 2  # a fixed 1.5 cm step takes the noise for edges
    towel = layered_towel(np.random.default_rng([21, 0]), folds=1)  # at 1.43 m
    _, a = first_grasp_error(towel)
    assert a.detection.jump == 0.015 and not any("noisy" in w for w in a.warnings)


def test_warm_up_loads_every_kernel_a_depth_frame_needs():
    import subprocess
    import sys

    code = """
import numpy as np, numba
from garment_perception.sim.camera import XTION_K, structured_light_noise
from garment_perception.sim.layered import layered_towel, render_layered_towel
from garment_perception.towel import _folds_nb, analyse_towel, warm_up
kernels = [k for k in vars(_folds_nb).values() if isinstance(k, numba.core.registry.CPUDispatcher)]
warm_up()
loaded = [len(k.signatures) for k in kernels]
for seed in range(4):  # other towels, through the noise model
    towel = layered_towel(np.random.default_rng([5, seed]), folds=seed % 4)
    rendering, _ = render_layered_towel(towel)
    noisy = structured_light_noise(rendering.depth, XTION_K, rng=np.random.default_rng(seed))
    analyse_towel(noisy, XTION_K, towel.graph.grasp_pixel)
print(sum(loaded), [len(k.signatures) for k in kernels] == loaded)
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split()
    assert int(out[0]) >= 10 and out[1] == "True"  # nothing left to load on a later frame
