import json

import numpy as np
import pytest

from garment_perception.bench.folding import fold_trials, score_axis
from garment_perception.errors import DegenerateContourError, EmptyMaskError
from garment_perception.folding import detect_fold, detect_folds
from garment_perception.geometry import Contour, Line, equivalent_major_axis, fold_polygon
from garment_perception.recognition import default_prototypes
from garment_perception.recognition.prototypes import PrototypeSet

from tests.shapes import SHIRT, TROUSERS

SHIRT_C = Contour(SHIRT * 2.5)
TROUSERS_C = Contour(TROUSERS * 2.5)
BOTH = PrototypeSet(("tshirt", "trousers"), (SHIRT_C, TROUSERS_C), ("shirt", "trousers"))


def _found(detection, truth, garment):
    d_rho, d_theta = score_axis(detection.axis, truth, origin=garment.centroid,
                                scale=equivalent_major_axis(garment))
    return detection.folded and d_rho <= 0.1 and d_theta <= 5.0


@pytest.mark.parametrize("garment,label", [(SHIRT_C, "tshirt"), (TROUSERS_C, "trousers")])
def test_random_folds_are_found_on_the_right_type(garment, label):
    trials = fold_trials(garment, 4, seed=11)
    hits = 0
    for trial in trials:
        found = detect_fold(trial["outline"], BOTH)
        hits += found.label == label and _found(found, trial["lines"][0], garment)
    assert hits >= 3


def test_result_parts_agree_with_each_other():
    line = Line(np.pi / 2, SHIRT_C.centroid[1])  # fold the bottom half up
    folded = fold_polygon(SHIRT_C, line).outline
    found = detect_fold(folded, BOTH)
    assert found.label == "tshirt" and _found(found, line, SHIRT_C)
    # no turn was applied, so the axis in the image is the axis on the prototype
    assert np.allclose(line.signed_distance(found.observed_axis), 0.0, atol=3.0)
    assert set(np.unique(found.fragments)) <= {-1, 0, 1, 2}
    assert (found.fragments == 2).sum() >= 3
    assert found.alternatives[0].cost == found.cost
    json.dumps(found.to_dict())


def test_unfolded_garment_is_reported_as_not_folded():
    found = detect_fold(SHIRT_C.transformed(rotation=0.4), BOTH)
    assert not found.folded
    assert found.label == "tshirt"
    assert "unfolded" in found.reason or "no fold" in found.reason


@pytest.mark.parametrize("name", ["star", "bar"])
def test_shape_of_no_known_type_is_not_a_fold(name):
    t = np.linspace(0, 2 * np.pi, 80, endpoint=False)
    radius = 100 + 40 * np.cos(5 * t)
    shape = {"star": np.column_stack([radius * np.cos(t), radius * np.sin(t)]),
             "bar": np.array([[0, 0], [0, 10], [400, 10], [400, 0]], float)}[name]
    found = detect_fold(Contour(shape), default_prototypes("folding"))
    assert not found.folded and found.reason


def test_bad_inputs_give_clear_errors():
    with pytest.raises(DegenerateContourError):
        detect_fold(np.array([[0, 0], [1, 1], [2, 2]]), BOTH)
    with pytest.raises(EmptyMaskError):
        detect_fold(np.zeros((40, 40), bool), BOTH)


def test_two_folds_of_a_shirt():
    # the left sleeve laid over the body, then the hem folded up
    first, second = Line(0.0, -70.0), Line(np.pi / 2, 150.0)
    twice = fold_polygon(fold_polygon(SHIRT_C, first).outline, second).outline
    found = detect_folds(twice, PrototypeSet(("tshirt",), (SHIRT_C,), ("shirt",)))
    assert found.folded and len(found.axes) == 2
    assert found.cost < found.single_cost
    scale = equivalent_major_axis(SHIRT_C)
    for truth in (first, second):
        errors = [score_axis(a, truth, origin=SHIRT_C.centroid, scale=scale)
                  for a in found.axes]
        assert any(d_rho <= 0.1 and d_theta <= 5.0 for d_rho, d_theta in errors)
