import numpy as np
import pytest
import shapely

from garment_perception.errors import DegenerateContourError
from garment_perception.geometry import (
    AXIS,
    BASE,
    FLAP,
    Contour,
    Line,
    fold_polygon,
    random_fold_line,
)

from tests.shapes import L_SHAPE, SHIRT, SQUARE, TROUSERS, U_SHAPE


@pytest.mark.parametrize("shape", [SQUARE, L_SHAPE, SHIRT, TROUSERS], ids=str)
def test_folded_area_is_the_union_of_base_and_reflected_flap(shape):
    rng = np.random.default_rng(0)
    for _ in range(5):
        line = random_fold_line(shape, rng)
        folded = fold_polygon(shape, line)
        union = shapely.union(folded.base, folded.flap)
        assert folded.outline.area == pytest.approx(shapely.Polygon(
            union.exterior if hasattr(union, "exterior") else union).area, rel=1e-6)
        # folding never grows the garment, and it hides at least the overlap
        assert folded.outline.area <= Contour(shape).area + 1e-6
        assert 0.1 <= folded.flap_fraction <= 0.5 + 1e-9


def test_fold_line_becomes_part_of_the_outline():
    folded = fold_polygon(SQUARE, Line(np.pi / 2, 10.0))  # fold the top strip down
    axis = folded.labels == AXIS
    assert axis.any()
    pts = folded.outline.points
    ends = np.concatenate([pts[axis], np.roll(pts, -1, axis=0)[axis]])
    assert np.allclose(ends[:, 1], 10.0)
    assert folded.outline.area == pytest.approx(40 * 30)


def test_flap_that_sticks_out_is_labelled_flap():
    # fold the left 30 of a 40-wide square: the reflected part reaches x = 60 > 40
    folded = fold_polygon(SQUARE, Line(0.0, 30.0), flap="negative")
    labels = set(folded.labels.tolist())
    assert labels == {BASE, FLAP, AXIS}
    assert folded.outline.points[:, 0].max() == pytest.approx(60.0)


def test_fold_choices_and_errors():
    small = fold_polygon(SQUARE, Line(0.0, 10.0), flap="smaller")
    large = fold_polygon(SQUARE, Line(0.0, 10.0), flap="larger")
    assert small.flap_fraction == pytest.approx(0.25)
    assert large.flap_fraction == pytest.approx(0.75)
    with pytest.raises(DegenerateContourError, match="does not cross"):
        fold_polygon(SQUARE, Line(0.0, -5.0))
    with pytest.raises(ValueError, match="flap must be"):
        fold_polygon(SQUARE, Line(0.0, 10.0), flap="top")
    with pytest.raises(DegenerateContourError):
        fold_polygon([[0, 0], [1, 1], [2, 2]], Line(0.0, 1.0))


def test_fold_across_both_arms_of_a_u_stays_one_piece():
    # the line cuts the U into three parts; reflection keeps every contact on the axis
    folded = fold_polygon(U_SHAPE, Line(np.pi / 2, 30.0), flap="negative")
    assert folded.outline.area == pytest.approx(Contour(U_SHAPE).area
                                                - 2 * 15 * 30, rel=1e-9)
    assert (folded.labels == AXIS).sum() >= 2


def test_random_fold_lines_are_seeded():
    a = random_fold_line(SHIRT, np.random.default_rng(7))
    b = random_fold_line(SHIRT, np.random.default_rng(7))
    assert a == b
