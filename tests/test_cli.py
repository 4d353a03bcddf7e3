import json

import cv2
import numpy as np
import pytest
from typer.testing import CliRunner

from garment_perception.cli.main import app
from garment_perception.datasets.synthetic import synthetic_shape, write_synthetic_dataset

from tests.cli_checks import one_line_error
from tests.shapes import disc_mask

runner = CliRunner()


@pytest.fixture
def shapes(tmp_path):
    folder = tmp_path / "shapes"
    write_synthetic_dataset(folder, per_class=3, seed=1, size=96,
                            kinds=("tshirt", "trousers", "towel"))
    return folder


def test_match_prints_a_cost_and_draws_a_picture(shapes, tmp_path):
    out = tmp_path / "match.png"
    r = runner.invoke(app, ["match", str(shapes / "tshirt-00.png"),
                            str(shapes / "tshirt-01.png"), "--out", str(out)])
    assert r.exit_code == 0, r.output
    assert "idsc cost" in r.output
    picture = cv2.imread(str(out))
    assert picture is not None and picture.shape[2] == 3 and picture.std() > 5


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda p: p.write_bytes(b"no image here"), "not a readable image"),
        (lambda p: cv2.imwrite(str(p), np.zeros((50, 50), np.uint8)), "uniform"),
        (lambda p: cv2.imwrite(str(p), (disc_mask(60, 1.2) * 255).astype(np.uint8)),
         "at least 16"),
        (lambda p: cv2.imwrite(str(p), ((disc_mask(100, 14, (30, 30)) |
                                         disc_mask(100, 14, (70, 70))) * 255).astype(np.uint8)),
         "components"),
    ],
)
def test_bad_inputs_give_one_line_and_exit_1(tmp_path, shapes, make, message):
    bad = tmp_path / "bad.png"
    make(bad)
    line = one_line_error(runner.invoke(app, ["match", str(bad), str(shapes / "towel-00.png")]))
    assert message in line


def test_unknown_method_and_missing_file(shapes):
    assert "method must be" in one_line_error(runner.invoke(
        app, ["match", str(shapes / "towel-00.png"), str(shapes / "towel-01.png"),
              "--method", "hog"]))
    assert "no such file" in one_line_error(runner.invoke(
        app, ["match", "missing.png", str(shapes / "towel-01.png")]))


def test_bench_retrieval_writes_the_documented_json(shapes, tmp_path):
    out = tmp_path / "r.json"
    r = runner.invoke(app, ["bench", "retrieval", "--data", str(shapes), "--method", "idsc",
                            "--jobs", "1", "--quiet", "--json", str(out)])
    assert r.exit_code == 0, r.output
    data = json.loads(out.read_text())
    for key in ("dataset", "method", "n_queries", "bullseye", "top_k", "seconds",
                "ms_per_match"):
        assert key in data
    assert data["n_queries"] == 9 and len(data["top_k"]) == 8
    assert data["bullseye"] > 0.8  # three clearly different garment types
    assert data["visibility_tolerance"] == 1.0


def test_batch_keeps_going_past_a_bad_file(shapes, tmp_path):
    (shapes / "broken.png").write_bytes(b"garbage")
    with (shapes / "manifest.csv").open("a") as fh:
        fh.write("broken.png,towel\n")
    out = tmp_path / "r.json"
    r = runner.invoke(app, ["bench", "retrieval", "--data", str(shapes), "--jobs", "2",
                            "--quiet", "--classes", "2", "--json", str(out)])
    assert r.exit_code == 0, r.output
    data = json.loads(out.read_text())
    assert data["n_queries"] == 6  # --classes 2 keeps tshirt and towel; broken.png is listed
    assert [f["file"].endswith("broken.png") for f in data["failures"]] == [True]
    assert "skipped" in r.output


def test_bench_retrieval_on_a_folder_without_manifest(tmp_path):
    assert "manifest.csv" in one_line_error(runner.invoke(
        app, ["bench", "retrieval", "--data", str(tmp_path)]))


def test_bench_speed_reports_every_method(tmp_path):
    out = tmp_path / "s.json"
    r = runner.invoke(app, ["bench", "speed", "--points", "40", "--contours", "3",
                            "--seconds", "0.05", "--json", str(out)])
    assert r.exit_code == 0, r.output
    data = json.loads(out.read_text())
    assert set(data["ms_per_match"]) == {"idsc", "sc", "opencv-sc"}
    assert data["points"] == 40 and data["ratio_opencv_sc_over_idsc"] > 0


def test_version():
    r = runner.invoke(app, ["--version"])
    assert r.exit_code == 0 and "garment-perception" in r.output


def test_synthetic_shapes_are_deterministic():
    assert np.array_equal(synthetic_shape("shorts", seed=7), synthetic_shape("shorts", seed=7))


def test_demo_generates_matches_and_retrieves(tmp_path):
    out = tmp_path / "demo"
    r = runner.invoke(app, ["demo", "--out", str(out), "--jobs", "1"])
    assert r.exit_code == 0, r.output
    assert (out / "match.png").is_file()
    idsc = json.loads((out / "retrieval-idsc.json").read_text())
    assert idsc["n_queries"] == 48 and idsc["bullseye"] > 0.5


def test_synthetic_writes_a_dataset_the_benchmark_reads(tmp_path):
    r = runner.invoke(app, ["synthetic", "--out", str(tmp_path / "s"), "--per-class", "2",
                            "--size", "64"])
    assert r.exit_code == 0, r.output
    assert len((tmp_path / "s" / "manifest.csv").read_text().splitlines()) == 13
    assert "per-class" in one_line_error(runner.invoke(
        app, ["synthetic", "--out", str(tmp_path / "t"), "--per-class", "0"]))


def test_simulate_folded_and_bench_simulated(tmp_path):
    r = runner.invoke(app, ["simulate", "folded", "--seed", "4", "--garment", "tshirt",
                            "--folds", "2", "--out", str(tmp_path / "one")])
    assert r.exit_code == 0, r.output
    meta = json.loads((tmp_path / "one" / "meta.json").read_text())
    assert meta["garment"] == "tshirt" and len(meta["fold_axis"]) == 2
    data = tmp_path / "set"
    r = runner.invoke(app, ["simulate", "dataset", "--kind", "folded", "--n", "3",
                            "--out", str(data), "--jobs", "1"])
    assert r.exit_code == 0, r.output
    assert "wrote 3 of 3 samples" in r.output
    r = runner.invoke(app, ["bench", "simulated", "--data", str(data), "--json",
                            str(tmp_path / "s.json"), "--montage", str(tmp_path / "m.png")])
    assert r.exit_code == 0, r.output
    assert json.loads((tmp_path / "s.json").read_text())["n"] == 3
    assert cv2.imread(str(tmp_path / "m.png")) is not None


def test_simulate_bad_options_are_one_line(tmp_path):
    r = runner.invoke(app, ["simulate", "folded", "--garment", "sock", "--out",
                            str(tmp_path)])
    assert "garment must be" in one_line_error(r)
    r = runner.invoke(app, ["simulate", "dataset", "--kind", "heap", "--n", "2",
                            "--out", str(tmp_path)])
    assert "kind must be" in one_line_error(r)
    r = runner.invoke(app, ["bench", "simulated", "--data", str(tmp_path)])
    assert "manifest.csv" in one_line_error(r)


def test_the_help_lists_every_command_and_keeps_brackets():
    r = runner.invoke(app, ["--help"])
    assert r.exit_code == 0
    for command in ("match", "classify", "segment", "live", "bench", "simulate",
                    "prototypes"):
        assert command in r.output
    assert "[sim] extra" in r.output  # rich markup once ate the brackets
