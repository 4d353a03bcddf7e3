"""The dataset machinery, exercised on folded scenes (exact geometry, no engine)."""

import csv
import json

import cv2
import numpy as np
import pytest

from garment_perception.bench.simulation import montage, summarise_dataset
from garment_perception.errors import DatasetError
from garment_perception.sim.crop import crop_sample
from garment_perception.sim.dataset import generate_dataset, sample_seed
from garment_perception.sim.flat import simulate_folded
from garment_perception.sim.sample import write_sample

from tests.sim.scenes import folded_towel


@pytest.fixture(scope="module")
def folded_set(tmp_path_factory):
    out = tmp_path_factory.mktemp("folded")
    summary = generate_dataset("folded", 4, seed=2, out=out, jobs=1, quiet=True)
    return out, summary


def test_dataset_writes_a_manifest_and_samples(folded_set):
    out, summary = folded_set
    assert len(summary.rows) == 4 and not summary.failures and summary.rejects == 0
    with (out / "manifest.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert [r["seed"] for r in rows] == [str(sample_seed(2, i)) for i in range(4)]
    for r in rows:
        assert (out / r["file"]).is_file() and r["scenario"] == "folded"
        meta = json.loads((out / r["file"]).parent.joinpath("meta.json").read_text())
        assert meta["fold_axis"] and meta["garment"] == r["label"]


def test_same_seed_same_dataset(folded_set, tmp_path):
    out, _ = folded_set
    generate_dataset("folded", 2, seed=2, out=tmp_path, jobs=2, quiet=True)
    for name in ("0000/depth_mm.png", "0001/depth_noisy_mm.png"):
        assert (tmp_path / name).read_bytes() == (out / name).read_bytes()


def test_summary_and_montage(folded_set, tmp_path):
    out, _ = folded_set
    s = summarise_dataset(out)
    assert s["n"] == 4 and s["failures"] == 0
    assert max(int(k) for k in s["layers_p99"]) >= 2  # folded: two layers at least
    png = montage(out, tmp_path / "m.png", image="depth_mm.png", columns=2)
    assert cv2.imread(str(png)).shape == (512, 512, 3)
    with pytest.raises(DatasetError, match="manifest"):
        summarise_dataset(tmp_path)


def test_bad_arguments(tmp_path):
    with pytest.raises(ValueError, match="kind"):
        generate_dataset("heap", 1, out=tmp_path)
    with pytest.raises(ValueError, match="n must"):
        generate_dataset("folded", 0, out=tmp_path)
    with pytest.raises(ValueError, match="folds"):
        simulate_folded(0, folds=3)
    with pytest.raises(ValueError, match="garment"):
        simulate_folded(0, garment="sock")


def test_folds_are_reflections_of_the_pattern():
    scene = simulate_folded(11, garment="towel", folds=1)
    axis = scene.fold_axis[0]
    normal = np.array([np.cos(axis["theta"]), np.sin(axis["theta"])])
    side = scene.rest[:, :2] @ normal - axis["rho"]
    moved = side > 0
    mirrored = scene.rest[moved, :2] - 2 * side[moved, None] * normal
    np.testing.assert_allclose(scene.vertices[moved, :2], mirrored, atol=1e-12)
    np.testing.assert_array_equal(scene.vertices[~moved, :2], scene.rest[~moved, :2])
    assert scene.vertices[moved, 2].min() > scene.vertices[~moved, 2].max()


def test_crop_keeps_coordinates_consistent(tmp_path):
    scene = folded_towel(fold_x=0.1)
    write_sample(scene, tmp_path / "full", noise_seed=0)
    x0, y0, w, h = crop_sample(tmp_path / "full", tmp_path / "crop", margin=4)
    full = json.loads((tmp_path / "full" / "meta.json").read_text())
    crop = json.loads((tmp_path / "crop" / "meta.json").read_text())
    for name, item in full["landmarks"].items():
        assert crop["landmarks"][name]["pixel"] == pytest.approx(
            [item["pixel"][0] - x0, item["pixel"][1] - y0])
    depth = cv2.imread(str(tmp_path / "crop" / "depth_mm.png"), cv2.IMREAD_UNCHANGED)
    assert depth.shape == (h, w) and crop["camera"]["width"] == w
    gt = np.load(tmp_path / "crop" / "gt.npz")
    # a vertex projects with the cropped K to the same cloth pixel as before
    k = gt["K"]
    p = scene.vertices[0]
    x, y = k[0, 0] * p[0] / p[2] + k[0, 2], k[1, 1] * p[1] / p[2] + k[1, 2]
    assert [x, y] == pytest.approx(crop["landmarks"]["corner_u0v0"]["pixel"])
    graph = json.loads((tmp_path / "crop" / "edge_graph.json").read_text())
    assert graph["image_size"] == [w, h]
    pts = np.array([pt for e in graph["edges"] for pt in e["polyline"]])
    assert pts.min() >= 0 and pts[:, 0].max() < w and pts[:, 1].max() < h
