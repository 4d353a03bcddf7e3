import numpy as np

from garment_perception.bench.folding import ctu_outline
from garment_perception.bench.grammar import ctu_landmark_name
from garment_perception.datasets.ctu import read_ctu_annotation
from garment_perception.grammar import ParseParameters, parse

ANY = ParseParameters(orientation="any")


def _example(shared_data, name):
    folder = shared_data / "garments" / "ctu-examples" / "example"
    note = read_ctu_annotation(folder / f"cloA{name}.yaml")
    truth = {ctu_landmark_name(k): v for k, v in note.landmarks().items()}
    return ctu_outline(folder / note.rgb), note, truth


def test_flat_pants_landmarks_match_the_annotation(shared_data):
    outline, note, truth = _example(shared_data, "00023")
    result = parse(outline, params=ANY)
    assert result.type == "trousers" and result.complete
    assert set(result.landmarks) == set(truth)
    errors = [np.hypot(*(result.landmarks[k] - truth[k])) for k in truth]
    assert np.mean(errors) < 15.0  # pixels of a 1280 x 1024 photo; measured 5.0


def test_folded_pants_get_a_hidden_leg_predicted(shared_data):
    outline, _, _ = _example(shared_data, "02321")
    result = parse(outline, params=ANY)
    assert result.type == "trousers" and not result.complete
    assert {h.role for h in result.hidden} & {"left_hem", "right_hem"}
    assert result.predicted_landmarks
