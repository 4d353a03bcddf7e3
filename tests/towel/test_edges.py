from pathlib import Path

import numpy as np
import pytest

from garment_perception.bench.towel import edge_agreement, run_edge_benchmark
from garment_perception.errors import InvalidDepthError
from garment_perception.imaging import read_image
from garment_perception.towel import read_edge_graph
from garment_perception.towel.edges import (
    detect_towel_edges,
    edge_rise,
    hough_segments,
    piece_polyline,
)

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures" / "sim"


def _step_scene():
    """A flat towel 1 m away with a flap 5 cm in front of its lower right part."""
    depth = np.zeros((240, 320), np.uint16)
    depth[40:200, 80:240] = 1000
    depth[120:200, 160:240] = 950
    return depth


def test_a_flap_in_front_gives_its_edges_and_the_silhouette():
    found = detect_towel_edges(_step_scene())
    pts = np.argwhere(found.edge_pixels)
    assert found.mask[100, 100] and not found.mask[10, 10]
    # the flap's upper and left borders are depth jumps inside the towel
    assert np.any((pts[:, 0] == 120) & (pts[:, 1] > 170) & (pts[:, 1] < 230))
    assert np.any((pts[:, 1] == 160) & (pts[:, 0] > 130) & (pts[:, 0] < 190))
    cats = {e.category() for e in found.graph.edges}
    assert {"vertical", "horizontal"} <= cats
    assert set(found.seconds) >= {"segmentation", "edge_pixels", "hough", "total"}


@pytest.mark.parametrize("shift", [(0, 0), (1, 3), (7, -5)])
def test_the_edges_move_with_the_towel(shift):
    # the front end works on the towel's bounding box and places the result back
    dy, dx = shift
    found = detect_towel_edges(_step_scene())
    moved = detect_towel_edges(np.roll(_step_scene(), shift, axis=(0, 1)))
    assert np.array_equal(np.roll(found.edge_pixels, shift, axis=(0, 1)), moved.edge_pixels)
    ends = sorted(map(tuple, np.round([e.ends for e in found.graph.edges], 6)
                      .reshape(-1, 4) + [dx, dy, dx, dy]))
    assert ends == sorted(map(tuple, np.round([e.ends for e in moved.graph.edges], 6)
                              .reshape(-1, 4)))


def test_the_bounding_box_gives_the_whole_frame_s_edge_pixels():
    # a wall behind the towel and holes at its border: the fill reads the towel alone
    from garment_perception.imaging.depth import depth_to_metres
    from garment_perception.towel.edges import depth_edge_pixels

    depth = _step_scene()
    depth[depth == 0] = 2500
    rng = np.random.default_rng(5)
    ys, xs = rng.integers(38, 203, 300), rng.integers(78, 243, 300)
    depth[ys, xs] = 0
    found = detect_towel_edges(depth)
    z = depth_to_metres(depth)
    assert np.array_equal(found.edge_pixels, depth_edge_pixels(z, found.mask, jump=0.015))


def test_a_step_keeps_its_edge_where_the_sensor_lost_the_pixels_next_to_it():
    # a structured-light sensor drops pixels next to a depth jump (the sensor-noise
    # model: 30 % of them); filled smoothly, a 2 cm step becomes two 1 cm steps, under
    # the 1.5 cm jump, and the flap's upper border breaks up
    depth = _step_scene()
    depth[120:200, 160:240] = 980  # a flap 2 cm in front
    rng = np.random.default_rng(3)
    next_to = np.zeros(depth.shape, bool)
    next_to[119:121, 165:235] = True  # both sides of the flap's upper border
    depth[next_to & (rng.random(depth.shape) < 0.3)] = 0
    pts = np.argwhere(detect_towel_edges(depth).edge_pixels)
    along = pts[(pts[:, 1] >= 165) & (pts[:, 1] < 235)]
    on_border = np.unique(along[np.abs(along[:, 0] - 119.5) <= 1.5, 1])
    assert len(on_border) >= 0.95 * 70


def test_fill_from_nearest_takes_a_nearest_valid_pixel():
    from garment_perception.towel.edges import _fill_from_nearest

    rng = np.random.default_rng(1)
    z = rng.random((30, 40)).astype(np.float32)
    valid = rng.random(z.shape) < 0.6
    filled = _fill_from_nearest(np.where(valid, z, 0), valid, ~valid)
    assert np.array_equal(filled[valid], z[valid])
    vy, vx = np.nonzero(valid)
    for y, x in np.argwhere(~valid):
        d = np.hypot(vy - y, vx - x)
        assert filled[y, x] in z[vy[d == d.min()], vx[d == d.min()]]


def test_holes_in_the_depth_are_not_edges():
    depth = _step_scene()
    rng = np.random.default_rng(0)
    holes = rng.random(depth.shape) < 0.05
    depth[holes & (depth > 0)] = 0  # dropped pixels inside the towel
    clean = detect_towel_edges(_step_scene()).edge_pixels.sum()
    holed = detect_towel_edges(depth).edge_pixels.sum()
    assert holed < 1.5 * clean


def test_simulated_towels_agree_with_their_ground_truth():
    for sample in sorted(FIXTURES.glob("towel-*")):
        truth = read_edge_graph(sample / "edge_graph.json")
        found = detect_towel_edges(read_image(sample / "depth_mm.png"))
        recall, precision = edge_agreement([e.polyline for e in found.graph.edges],
                                           [e.polyline for e in truth.edges])
        assert recall > 0.6 and precision > 0.5, (sample.name, recall, precision)


def test_the_benchmark_reads_a_folder_and_lists_failures(tmp_path):
    r = run_edge_benchmark(FIXTURES)
    assert r["n"] == 4 and {"recall", "precision", "ms_per_frame", "ms_per_stage"} <= set(r)
    assert [f["sample"] for f in r["failures"]] == ["hanging", "lowest-point-shorts-0003"]


def _distance_to_polyline(points, polyline):
    a, b = polyline[:-1], polyline[1:]
    d = b - a
    t = np.clip(np.einsum("pk,sk->ps", points, d) - np.einsum("sk,sk->s", a, d),
                0, None) / np.einsum("sk,sk->s", d, d)
    t = np.clip(t, 0, 1)
    nearest = a[None] + t[..., None] * d[None]
    return np.min(np.hypot(*(points[:, None] - nearest).transpose(2, 0, 1)), axis=1)


def test_a_curved_piece_is_followed_within_the_tolerance_and_a_chord_is_not():
    x = np.arange(0.0, 121.0)
    arc = np.c_[x, np.round(40 - np.sqrt(160.0 ** 2 - (x - 60) ** 2) + 160)]  # sagitta 12
    rng = np.random.default_rng(0)
    pixels = rng.permutation(arc)  # the order of the pixels does not matter
    line = piece_polyline(pixels, epsilon=2.0)
    ends = line[[0, -1]] if line[0, 0] < line[-1, 0] else line[[-1, 0]]
    # the ends on the line fitted next to them: off the arc's end pixels by its bend
    assert np.hypot(*(ends - arc[[0, -1]]).T).max() < 1.5
    assert _distance_to_polyline(arc, line).max() <= 2.5
    chord = piece_polyline(pixels, epsilon=np.inf)
    assert len(chord) == 2 and _distance_to_polyline(arc, chord).max() > 10


def test_a_straight_piece_with_a_rounded_end_keeps_its_heading():
    # a straight edge whose last few pixels bend away, as a thinned corner does
    x = np.arange(0.0, 80.0)
    pixels = np.c_[x, 0.5 * x]
    pixels = np.vstack([pixels, [[80, 41], [81, 43], [81, 45]]])
    line = piece_polyline(pixels)
    if line[0, 0] > line[-1, 0]:
        line = line[::-1]
    heading = line[-1] - line[-2]  # at the rounded end
    assert np.degrees(np.arctan2(heading[1], heading[0])) == pytest.approx(26.57, abs=3.0)
    assert np.degrees(np.arctan2(*(line[-1] - line[-2])[::-1])) < 35
    bent = piece_polyline(pixels, end_run=0.0)  # without the merge, the end turns
    bent = bent[::-1] if bent[0, 0] > bent[-1, 0] else bent
    assert np.degrees(np.arctan2(*(bent[-1] - bent[-2])[::-1])) > 45


def test_hough_output_is_always_n_by_4():
    assert hough_segments(np.zeros((20, 20), np.uint8)).shape == (0, 4)


def test_no_towel_in_view_is_a_clear_error():
    with pytest.raises(InvalidDepthError):
        detect_towel_edges(np.zeros((30, 30), np.uint16))


def test_edge_rise_tells_a_fold_from_a_hem_on_a_tilted_sheet():
    # a sheet tilted in depth (1 mm per pixel) ending at x = 60; behind it, background
    x = np.arange(100, dtype=float)
    sheet = np.tile(np.where(x < 60, 1.0 + 0.001 * x, 0.0), (50, 1))
    edge = np.array([[60.0, 5.0], [60.0, 45.0]])
    assert abs(edge_rise(sheet, edge)) < 1e-6  # a hem: the sheet is flat to its end
    fold = sheet.copy()
    fold[:, 57:60] += [0.001, 0.003, 0.006]  # turning away over its last 3 pixels
    assert abs(edge_rise(fold, edge) - 0.006) < 1e-6
    # an edge drawn the other way, or with cloth further back behind it, reads the same
    assert abs(edge_rise(fold, edge[::-1]) - 0.006) < 1e-6
    fold[:, 60:] = 1.5
    assert abs(edge_rise(fold, edge) - 0.006) < 1e-6
    assert np.isnan(edge_rise(np.zeros((50, 100)), edge))  # no depth
    assert np.isnan(edge_rise(sheet, edge[:1]))  # no length


# --- the geometry of the edges, on layered towels rendered to depth ----------------

def _distance_to_edges(points, graph):
    return np.min([_distance_to_polyline(points, e.polyline) for e in graph.edges], axis=0)


def _layered_detection(seed, folds):
    from garment_perception.sim.layered import layered_towel, render_layered_towel
    from garment_perception.towel.edges import detect_towel_edges

    towel = layered_towel(np.random.default_rng(seed), folds=folds)
    rendering, _ = render_layered_towel(towel, gap=0.02)
    return towel, detect_towel_edges(rendering.depth, grasp_pixel=towel.graph.grasp_pixel)


def test_the_corners_of_a_flat_towel_are_found_where_its_sides_cross():
    # the thinned outline rounds each corner: the sides' lines, not their end pixels
    # (chords between the end pixels put the lowest corner about 3 px inside)
    for seed in range(3):
        towel, det = _layered_detection([12, seed], 0)
        found = np.array([j.xy for j in det.graph.junctions])
        far = [j.xy for j in towel.graph.junctions  # the corners away from the grasp point
               if np.hypot(*(j.xy - towel.graph.grasp_pixel)) > 30]
        assert len(far) == 3
        for xy in far:
            assert np.hypot(*(found - xy).T).min() < 2.0
        for e in det.graph.edges:  # and each side lies on its true side all along
            assert _distance_to_edges(e.polyline, towel.graph).max() < 1.5


def test_two_folds_of_one_direction_leaving_g_are_two_edges_not_one_between():
    # dev towel [0, 33]: two folds leave G 25 degrees apart, both within the vertical
    # category, and meet there: one connected piece of edge pixels shaped like a V
    towel, det = _layered_detection([0, 33], None)
    for e in det.graph.edges:
        assert _distance_to_edges(e.polyline, towel.graph).max() < 3.0, e.polyline
