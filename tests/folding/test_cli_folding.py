import json

import cv2
import numpy as np
from typer.testing import CliRunner

from garment_perception.cli.main import app
from garment_perception.geometry import Line, fold_polygon
from garment_perception.recognition import default_prototypes

runner = CliRunner()


def _folded_mask(path, *, folded=True):
    """A shipped T-shirt outline, its hem folded up (or not), filled into a PNG."""
    c = default_prototypes("folding").contours[0]
    outline = fold_polygon(c, Line(np.pi / 2, c.centroid[1] + 40)).outline if folded else c
    pts = outline.transformed(rotation=0.5, scale=0.8).points
    pts = pts - pts.min(axis=0) + 30
    mask = np.zeros((int(pts[:, 1].max()) + 30, int(pts[:, 0].max()) + 30), np.uint8)
    cv2.fillPoly(mask, [np.round(pts).astype(np.int32)], 255)
    cv2.imwrite(str(path), mask)
    return path


def test_fold_prints_json_with_a_move_and_draws(tmp_path):
    mask = _folded_mask(tmp_path / "m.png")
    out = tmp_path / "fold.png"
    r = runner.invoke(app, ["fold", str(mask), "--mask", str(mask), "--json",
                            "--out", str(out)])
    assert r.exit_code == 0, r.output
    doc = json.loads(r.output)
    assert doc["folded"] and doc["label"] == "tshirt"
    assert abs(doc["axis"]["theta_degrees"] - 90) < 5
    assert set(doc["unfolding_move"]) >= {"grasp", "place", "flap_on_top"}
    assert cv2.imread(str(out)) is not None


def test_unfolded_garment_says_so(tmp_path):
    mask = _folded_mask(tmp_path / "m.png", folded=False)
    r = runner.invoke(app, ["fold", str(mask), "--mask", str(mask)])
    assert r.exit_code == 0, r.output
    assert "no fold found" in r.output


def test_bad_requests_are_one_line(tmp_path):
    bad = tmp_path / "bad.png"
    bad.write_bytes(b"not an image")
    r = runner.invoke(app, ["fold", str(bad)])
    assert r.exit_code == 1
    lines = r.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:")
    r = runner.invoke(app, ["bench", "folding", "--data", str(tmp_path),
                            "--garments", str(tmp_path / "none.csv")])
    assert r.exit_code == 1 and "no such garment listing" in r.output
