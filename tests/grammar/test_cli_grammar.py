import json

import cv2
import numpy as np
import pytest
from typer.testing import CliRunner

from garment_perception.cli.main import app
from garment_perception.datasets.synthetic import write_synthetic_dataset
from garment_perception.grammar import load_grammar

from tests.cli_checks import one_line_error

runner = CliRunner()
KINDS = ("trousers", "tshirt", "longsleeve")
ANY = ["--orientation", "any"]


@pytest.fixture(scope="module")
def garments(tmp_path_factory):
    folder = tmp_path_factory.mktemp("garments")
    write_synthetic_dataset(folder, per_class=8, seed=4, size=200, kinds=KINDS)
    return folder


@pytest.fixture(scope="module")
def grammar_file(garments, tmp_path_factory):
    out = tmp_path_factory.mktemp("grammar") / "g.json"
    r = runner.invoke(app, ["grammar", "train", "--data", str(garments), "--out", str(out),
                            "--split", "", "--label-column", "label", "--jobs", "1", *ANY])
    assert r.exit_code == 0, r.output
    return out


def test_training_writes_a_grammar_with_learned_ranges(grammar_file):
    g = load_grammar(grammar_file)
    assert {"trousers", "tshirt"} <= set(g.learned)
    lo, hi = g.learned["trousers"]["ranges"]["leg_ratio"]
    assert lo < 1.0 < hi


def test_parse_prints_json_and_draws(garments, grammar_file, tmp_path):
    mask = garments / "trousers-00.png"
    out = tmp_path / "parse.png"
    r = runner.invoke(app, ["parse", str(mask), "--mask", str(mask), "--grammar",
                            str(grammar_file), *ANY, "--json", "--out", str(out)])
    assert r.exit_code == 0, r.output
    doc = json.loads(r.output)
    assert doc["type"] == "trousers"
    assert {"roles", "landmarks", "hidden", "tree", "primitives", "alternatives"} <= set(doc)
    assert "crotch" in doc["landmarks"]
    picture = cv2.imread(str(out))
    assert picture is not None and picture.shape[1] > cv2.imread(str(mask)).shape[1]


def test_bench_grammar_writes_the_promised_keys(garments, grammar_file, tmp_path):
    out = tmp_path / "bench.json"
    picture = tmp_path / "confusion.png"
    r = runner.invoke(app, ["bench", "grammar", "--data", str(garments), "--split", "",
                            "--label-column", "label", "--grammar", str(grammar_file),
                            *ANY, "--jobs", "1", "--json", str(out),
                            "--confusion", str(picture)])
    assert r.exit_code == 0, r.output
    assert cv2.imread(str(picture)) is not None
    doc = json.loads(out.read_text())
    assert {"accuracy", "trousers_vs_tops_accuracy", "per_class_recall", "confusion",
            "n_images", "ms_per_image"} <= set(doc)
    assert doc["n_images"] == 3 * 8
    assert sum(sum(row.values()) for row in doc["confusion"].values()) == 24


def test_bad_files_give_one_line(tmp_path, grammar_file):
    broken = tmp_path / "broken.png"
    broken.write_bytes(b"\x89PNG\r\n\x1a\n not really")
    assert "broken.png" in one_line_error(runner.invoke(app, ["parse", str(broken)]))
    blank = tmp_path / "blank.png"
    cv2.imwrite(str(blank), np.zeros((50, 50), np.uint8))
    one_line_error(runner.invoke(app, ["parse", str(blank), "--mask", str(blank)]))
    one_line_error(runner.invoke(app, ["parse", str(blank), "--grammar",
                                        str(tmp_path / "missing.json")]))
