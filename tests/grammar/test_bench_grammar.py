import numpy as np

from garment_perception.bench.grammar import ctu_landmark_name, run_grammar_ctu, run_topdown
from garment_perception.geometry import Contour
from garment_perception.grammar import default_grammar, train_grammar

from tests.shapes import garment_points

TYPES = ("trousers", "shorts", "tshirt", "longsleeve", "skirt")


def test_topdown_folds_each_limb_of_complete_parses_and_reports_the_keys():
    outlines = [garment_points(t, s, jitter=0.15) for t in TYPES for s in range(100, 130)]
    labels = [t for t in TYPES for _ in range(30)]
    grammar, _ = train_grammar(outlines, labels)
    test = [Contour(garment_points(t, s)) for t in ("trousers", "tshirt") for s in range(4)]
    r = run_topdown(test, ["trousers"] * 4 + ["tshirt"] * 4, grammar)
    assert r["n_outlines"] == 8 and r["n_folds"] == 16  # two limbs each
    assert 0.0 <= r["hidden_predicted"] <= 1.0 and 0.0 <= r["type_kept"] <= 1.0
    scored = [x for x in r["records"] if "normalised_error" in x]
    assert len(scored) == round(r["hidden_predicted"] * r["n_folds"])
    assert all(np.isfinite(x["normalised_error"]) for x in scored)


def test_ctu_names_are_read_in_our_spelling():
    assert ctu_landmark_name("rigth-leg-outer") == "right-leg-outer"
    assert ctu_landmark_name("left-sleave-inner") == "left-sleeve-inner"


def test_ctu_benchmark_scores_every_example(shared_data, tmp_path):
    r = run_grammar_ctu(shared_data / "garments" / "ctu-examples", default_grammar(),
                        out_dir=tmp_path)
    assert set(r) == {"cloA00023.yaml", "cloA01158.yaml", "cloA02321.yaml"}
    flat = r["cloA00023.yaml"]["polygon"]
    # the annotated polygon's nodes are the landmarks: parsed exactly
    assert flat["type"] == "trousers" and flat["mean_error_px"] < 1.0
    assert len(list(tmp_path.glob("grammar-ctu-*.jpg"))) == 3
