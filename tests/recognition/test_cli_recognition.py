import json

import cv2
import numpy as np
import pytest
from typer.testing import CliRunner

from garment_perception.cli.main import app
from garment_perception.datasets.synthetic import write_synthetic_dataset

from tests.cli_checks import one_line_error

runner = CliRunner()
KINDS = ("tshirt", "trousers", "skirt")


@pytest.fixture(scope="module")
def garments(tmp_path_factory):
    folder = tmp_path_factory.mktemp("garments")
    write_synthetic_dataset(folder, per_class=5, seed=2, size=120, kinds=KINDS)
    return folder


@pytest.fixture(scope="module")
def prototypes(garments, tmp_path_factory):
    out = tmp_path_factory.mktemp("protos") / "p.npz"
    r = runner.invoke(app, ["prototypes", "build", "--data", str(garments), "--out", str(out),
                            "--split", "", "--label-column", "label", "--jobs", "1",
                            "--sheet", str(out.with_suffix(".png"))])
    assert r.exit_code == 0, r.output
    return out


def test_prototypes_are_built_shown_and_drawn(prototypes):
    assert cv2.imread(str(prototypes.with_suffix(".png"))) is not None
    r = runner.invoke(app, ["prototypes", "show", str(prototypes)])
    assert r.exit_code == 0 and all(k in r.output for k in KINDS)


def test_classify_prints_json_and_draws_the_overlay(garments, prototypes, tmp_path):
    out = tmp_path / "overlay.png"
    r = runner.invoke(app, ["classify", str(garments / "trousers-03.png"), "--prototypes",
                            str(prototypes), "--json", "--out", str(out)])
    assert r.exit_code == 0, r.output
    result = json.loads(r.output)
    assert result["label"] in KINDS and set(result["ranking"]) == set(KINDS)
    assert result["correspondences"] and "prototype_point" in result["correspondences"][0]
    overlay = cv2.imread(str(out))
    assert overlay is not None and overlay.shape[:2] == (120, 120)


def test_a_given_mask_wins(garments, prototypes, tmp_path):
    photo = np.full((120, 120, 3), 90, np.uint8)
    cv2.imwrite(str(tmp_path / "photo.png"), photo)
    r = runner.invoke(app, ["classify", str(tmp_path / "photo.png"), "--mask",
                            str(garments / "skirt-01.png"), "--prototypes", str(prototypes)])
    assert r.exit_code == 0, r.output


def test_bench_recognition_writes_the_documented_json(garments, prototypes, tmp_path):
    out, png = tmp_path / "r.json", tmp_path / "c.png"
    r = runner.invoke(app, ["bench", "recognition", "--data", str(garments), "--split", "",
                            "--label-column", "label", "--prototypes", str(prototypes),
                            "--jobs", "1", "--json", str(out), "--confusion", str(png)])
    assert r.exit_code == 0, r.output
    result = json.loads(out.read_text())
    for key in ("accuracy", "per_class_recall", "confusion", "n_images", "ms_per_image",
                "method"):
        assert key in result
    assert result["n_images"] == 15 and result["confusion"]["labels"][-1] == "unknown"
    assert np.sum(result["confusion"]["matrix"]) == 15
    assert cv2.imread(str(png)) is not None


def test_a_bad_file_in_a_batch_is_listed_and_the_rest_go_on(garments, prototypes, tmp_path):
    folder = tmp_path / "data"
    folder.mkdir()
    for f in ("skirt-00.png", "tshirt-00.png"):
        (folder / f).write_bytes((garments / f).read_bytes())
    (folder / "broken.png").write_bytes(b"not a png")
    (folder / "manifest.csv").write_text("file,type,split\nskirt-00.png,skirt,val\n"
                                         "tshirt-00.png,tshirt,val\nbroken.png,skirt,val\n"
                                         "other.png,,val\n")
    out = tmp_path / "r.json"
    r = runner.invoke(app, ["bench", "recognition", "--data", str(folder), "--split", "val",
                            "--prototypes", str(prototypes), "--jobs", "1", "--json", str(out)])
    assert r.exit_code == 0, r.output
    result = json.loads(out.read_text())
    assert result["n_images"] == 2 and [f["file"] for f in result["failures"]] == ["broken.png"]


def test_segment_writes_masks_and_a_review_list(garments, tmp_path):
    r = runner.invoke(app, ["segment", "--data", str(garments), "--out", str(tmp_path / "m"),
                            "--label-column", "label", "--jobs", "1"])
    assert r.exit_code == 0, r.output
    assert (tmp_path / "m" / "skirt-00.png").is_file()
    assert len((tmp_path / "m" / "review.csv").read_text().splitlines()) == 16


@pytest.mark.parametrize("args, message", [
    (["classify", "missing.png"], "missing.png"),
    (["classify", "{garments}/skirt-00.png", "--prototypes", "nope.npz"], "nope.npz"),
    (["prototypes", "build", "--data", "{garments}", "--out", "x.npz", "--split", "",
      "--label-column", "label", "--per-class", "auto", "--random"], "random"),
    (["bench", "recognition", "--data", "{garments}", "--split", "test", "--label-column",
      "label"], "split"),
])
def test_bad_requests_are_one_line(garments, args, message, tmp_path):
    args = [a.format(garments=garments) for a in args]
    assert message in one_line_error(runner.invoke(app, args))


def photo(mask, colour=(200, 40, 40)):
    rng = np.random.default_rng(0)
    img = rng.integers(60, 90, mask.shape + (3,)).astype(np.uint8)
    img[mask] = colour
    return img


def write_rgb(path, img):
    cv2.imwrite(str(path), img[:, :, ::-1])
    return str(path)


def test_bad_photos_give_clear_answers(prototypes, tmp_path):
    def classify(*extra):
        return runner.invoke(app, ["classify", *extra, "--prototypes", str(prototypes)])

    uniform = write_rgb(tmp_path / "empty.png", np.full((120, 160, 3), 128, np.uint8))
    assert "no garment" in one_line_error(classify(uniform))
    two = np.zeros((120, 200), bool)
    two[30:90, 20:80] = True
    two[30:90, 120:180] = True
    assert "components" in one_line_error(classify(write_rgb(tmp_path / "two.png",
                                                             photo(two))))
    cut = np.zeros((120, 160), bool)
    cut[40:, 50:110] = True  # runs off the bottom of the picture
    r = classify(write_rgb(tmp_path / "cut.png", photo(cut)))
    assert r.exit_code == 0 and "cut by the image border" in r.output
    (tmp_path / "corrupt.jpg").write_bytes(b"\xff\xd8\xff\xe0 not really a jpeg")
    assert "corrupt.jpg" in one_line_error(classify(str(tmp_path / "corrupt.jpg")))
    black = tmp_path / "black_depth.png"
    cv2.imwrite(str(black), np.zeros((120, 160), np.uint16))
    line = one_line_error(classify(write_rgb(tmp_path / "rgb.png", photo(cut)), "--depth",
                                   str(black)))
    assert "no valid pixel" in line


def test_colour_and_depth_together(tmp_path):
    from garment_perception.bench.segmentation import iou
    from garment_perception.imaging.segmentation import rgbd_mask

    truth = np.zeros((120, 160), bool)
    truth[20:100, 40:120] = True
    depth = np.where(truth, 900, 2000).astype(np.uint16)
    depth[20:24] = 0  # the depth camera misses the top edge
    found = rgbd_mask(photo(truth), depth)
    assert iou(found, truth) > 0.95
