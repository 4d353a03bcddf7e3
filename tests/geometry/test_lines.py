import numpy as np
import pytest

from garment_perception.errors import DegenerateContourError
from garment_perception.geometry import Line, apply_transform, fit_similarity, line_difference

from tests.shapes import L_SHAPE, SQUARE


@pytest.mark.parametrize("theta", [-4.0, -np.pi, 0.0, 1.0, np.pi, 7.5])
def test_line_is_canonical_and_keeps_its_points(theta):
    line = Line(theta, 3.0)
    assert 0.0 <= line.theta < np.pi
    # the point rho * normal of the original parametrisation lies on the canonical line
    p = 3.0 * np.array([np.cos(theta), np.sin(theta)])
    assert abs(line.signed_distance(p)[0]) < 1e-9


def test_line_through_points_and_reflection():
    rng = np.random.default_rng(0)
    p, q = rng.normal(size=2) * 10, rng.normal(size=2) * 10
    line = Line.through(p, q)
    assert np.allclose(line.signed_distance([p, q]), 0.0, atol=1e-9)
    pts = rng.normal(size=(20, 2)) * 20
    back = line.reflect(line.reflect(pts))
    assert np.allclose(back, pts)
    assert np.allclose(line.signed_distance(line.reflect(pts)), -line.signed_distance(pts))


def test_line_through_one_point_twice_is_an_error():
    with pytest.raises(DegenerateContourError, match="two distinct points"):
        Line.through((1, 1), (1, 1))


def test_line_difference_wraps_at_pi():
    a = Line(0.001, 5.0)
    b = Line(np.pi - 0.001, -5.0)  # the same line, nearly
    d_rho, d_theta = line_difference(a, b)
    assert d_rho < 1e-9 and d_theta == pytest.approx(0.002)


def test_segments_inside_a_concave_polygon():
    line = Line(np.pi / 2, 50.0)  # y = 50 crosses the L's foot only
    pieces = line.segments_inside(L_SHAPE)
    assert pieces.shape == (1, 2, 2)
    assert sorted(pieces[0, :, 0]) == pytest.approx([0.0, 60.0])
    assert Line(0.0, 100.0).segments_inside(SQUARE).shape == (0, 2, 2)


def test_transformed_line_follows_its_points():
    rng = np.random.default_rng(1)
    m = np.column_stack([rng.normal(size=(2, 2)), rng.normal(size=2)])
    line = Line.through((0, 0), (3, 4))
    moved = line.transformed(m)
    assert np.allclose(moved.signed_distance(apply_transform(m, [[0, 0], [3, 4]])), 0,
                       atol=1e-9)


@pytest.mark.parametrize("reflection", [False, True])
def test_fit_similarity_recovers_a_known_map(reflection):
    rng = np.random.default_rng(2)
    src = rng.normal(size=(30, 2)) * 50
    a = 0.7
    rot = 1.8 * np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    if reflection:
        rot = rot @ np.diag([1.0, -1.0])
    dst = src @ rot.T + [5.0, -3.0]
    m, rms = fit_similarity(src, dst, reflection=reflection)
    assert rms < 1e-9
    assert np.allclose(m[:, :2], rot) and np.allclose(m[:, 2], [5.0, -3.0])


def test_fit_similarity_rejects_coincident_points():
    with pytest.raises(ValueError, match="coincide"):
        fit_similarity(np.ones((4, 2)), np.zeros((4, 2)))
