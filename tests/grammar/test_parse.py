import numpy as np
import pytest

from garment_perception.errors import EmptyMaskError
from garment_perception.grammar import (
    ParseParameters,
    parse,
    parse_configurations,
    report_grammar,
    train_grammar,
)
from garment_perception.grammar.parse import _in_frame
from garment_perception.grammar.primitives import extract_primitives

from tests.shapes import garment_points

TYPES = ("trousers", "shorts", "tshirt", "longsleeve", "skirt")
HAND = ParseParameters(ranges="hand")


def _outline(kind, seed, *, jitter=0.0):
    return garment_points(kind, seed, jitter=jitter)


@pytest.fixture(scope="module")
def trained():
    outlines = [_outline(t, s, jitter=0.15) for t in TYPES for s in range(100, 130)]
    labels = [t for t in TYPES for _ in range(30)]
    grammar, report = train_grammar(outlines, labels)
    assert all(report[t]["parsed"] >= 25 for t in TYPES), report
    return grammar


@pytest.mark.parametrize("kind", TYPES)
def test_generated_garments_parse_completely_to_their_type(kind, trained):
    for seed in range(3):
        result = parse(_outline(kind, seed), trained)
        assert (result.type, result.complete) == (kind, True), (seed, result.alternatives)
        assert result.hidden == ()


def test_hand_set_ranges_parse_without_training():
    assert parse(_outline("trousers", 0), report_grammar(), params=HAND).type == "trousers"


def test_every_derivation_is_kept_not_the_first():
    ps = extract_primitives(_outline("trousers", 1))
    prims = _in_frame(ps, 0.0)[0]
    configs = parse_configurations(report_grammar(), prims)
    (full,) = configs["Trousers"]
    derivations = {c.symbol for c in full.children}
    assert derivations == {"trousers_4_5", "trousers_4_6", "trousers_5_6"}


def test_trousers_name_the_ctu_landmarks(trained):
    result = parse(_outline("trousers", 2), trained)
    assert set(result.landmarks) == {"left-leg-outer", "left-leg-inner", "crotch",
                                     "right-leg-inner", "right-leg-outer", "top-right",
                                     "top-left"}
    # facing the camera, the wearer's left leg is on the image's right
    assert result.landmarks["left-leg-outer"][0] > result.landmarks["right-leg-outer"][0]


def test_turned_garments_need_orientation_any(trained):
    pts = _outline("tshirt", 4)
    turned = (pts - 400) @ np.array([[0.0, -1.0], [1.0, 0.0]]).T + 400
    result = parse(turned, trained, params=ParseParameters(orientation="any"))
    assert result.type == "tshirt" and abs(abs(result.orientation) - 90) < 10


def test_a_leg_without_its_hem_is_predicted_top_down(trained):
    pts = _outline("trousers", 5)
    flat = parse(pts, trained)
    hem = flat.roles["right_hem"]
    # the leg ends in a point (its hem folded under, say): no Pi there any more
    near = [int(np.argmin(np.hypot(*(pts - c).T))) for c in hem.corners]
    tip = hem.centre + 0.4 * hem.width * np.array([np.cos(hem.direction),
                                                   np.sin(hem.direction)])
    pointed = np.delete(pts, near, axis=0)
    pointed = np.insert(pointed, min(near), tip, axis=0)
    result = parse(pointed, trained)
    assert result.type in ("trousers", "shorts") and not result.complete
    (hidden,) = result.hidden
    assert hidden.role == "right_hem"
    guess = np.array([hidden.points["right_hem.left"], hidden.points["right_hem.right"]])
    truth = hem.corners[np.argsort(hem.corners[:, 0])]
    assert np.hypot(*(guess - truth).T).mean() < 0.15 * flat.primitives.size
    assert hidden.uncertainty > 0
    assert set(result.predicted_landmarks) == {"left-leg-inner", "left-leg-outer"}


def test_shapes_without_garment_structure_are_unknown_not_errors(trained):
    t = np.linspace(0, 2 * np.pi, 300, endpoint=False)
    disc = parse(np.c_[np.cos(t), np.sin(t)] * 100 + 200, trained)
    assert disc.type == "unknown" and disc.reason == "no primitives on the outline"
    star_r = 100 + 60 * np.cos(7 * t)
    star = parse(np.c_[star_r * np.cos(t), star_r * np.sin(t)] + 300, trained)
    assert star.type == "unknown" and star.reason
    assert star.to_dict()["type"] == "unknown"  # the partial parse is still reported


def test_bad_masks_raise_the_library_errors(trained):
    with pytest.raises(EmptyMaskError):
        parse(np.zeros((40, 40), bool), trained)
    with pytest.raises(ValueError, match="no type 'dress'"):
        parse(_outline("skirt", 0), trained, types=["dress"])
    with pytest.raises(ValueError, match="orientation"):
        ParseParameters(orientation="sideways")
