"""The shipped simulated samples (cropped) are consistent, so perception tests can use them.

They were written by `garment simulate dataset` and cropped by `sim.crop.crop_sample`; see
tests/fixtures/sim/README.md for the commands.
"""

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from garment_perception.sim.edge_graph import GRAPH_FORMAT

FIXTURES = Path(__file__).parents[1] / "fixtures" / "sim"
SAMPLES = sorted(p for p in FIXTURES.iterdir() if (p / "meta.json").is_file())


def test_fixtures_are_shipped():
    kinds = {json.loads((p / "meta.json").read_text())["scenario"] for p in SAMPLES}
    assert {"towel-corner", "towel-regrasp", "lowest-point"} <= kinds


@pytest.mark.parametrize("sample", SAMPLES, ids=[p.name for p in SAMPLES])
def test_fixture_is_consistent(sample):
    meta = json.loads((sample / "meta.json").read_text())
    depth = cv2.imread(str(sample / "depth_mm.png"), cv2.IMREAD_UNCHANGED)
    mask = cv2.imread(str(sample / "mask.png"), cv2.IMREAD_GRAYSCALE) > 0
    gt = np.load(sample / "gt.npz")
    assert depth.dtype == np.uint16 and depth.shape == mask.shape
    assert depth.shape == (meta["camera"]["height"], meta["camera"]["width"])
    np.testing.assert_array_equal(depth > 0, mask)
    np.testing.assert_array_equal(gt["triangle"] >= 0, mask)
    assert (gt["layers"][mask] >= 1).all()
    assert abs(meta["max_edge_strain_away_from_grippers"]) < 0.25
    # every visible landmark projects onto the cloth at its own depth (within 1 cm)
    for item in meta["landmarks"].values():
        if item["visible"]:
            x, y = (int(round(c)) for c in item["pixel"])
            window = depth[max(0, y - 1):y + 2, max(0, x - 1):x + 2]
            z = (np.asarray(item["xyz"] + [1.0]) @ np.asarray(
                meta["camera"]["camera_from_world"]).T)[2]
            assert window.max() > 0 and abs(window[window > 0].min() / 1000 - z) < 0.01
    graph_file = sample / "edge_graph.json"
    if meta["garment"] == "towel":
        graph = json.loads(graph_file.read_text())
        assert graph["format"] == GRAPH_FORMAT and graph["edges"]
        pts = np.array([p for e in graph["edges"] for p in e["polyline"]])
        assert (pts >= -1).all() and (pts[:, 0] <= depth.shape[1]).all()
        assert {e["kind"] for e in graph["edges"]} <= {"hem", "fold"}
