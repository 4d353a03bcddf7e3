import numpy as np
import pytest

from garment_perception.geometry import Contour
from garment_perception.shape.delta import (
    _longest_matches_reference,
    delta_descriptor,
    longest_matches,
    partial_matches,
)

from tests.shapes import NAMED


@pytest.mark.parametrize("n,m", [(9, 12), (16, 13), (20, 20)])
@pytest.mark.parametrize("seed", [0, 1])
def test_kernel_matches_the_plain_definition(n, m, seed):
    rng = np.random.default_rng(seed)
    dq = delta_descriptor(rng.normal(size=(n, 2)).cumsum(axis=0))
    dp = delta_descriptor(rng.normal(size=(m, 2)).cumsum(axis=0))
    limit = min(n, m) - 1
    fast = longest_matches(dq, dp, max_cost=0.9, max_step_cost=1.1, min_length=3,
                           max_length=limit)
    slow = _longest_matches_reference(dq, dp, 0.9, 1.1, 3, limit)
    assert np.array_equal(fast[0], slow[0])
    assert np.allclose(fast[1], slow[1])
    assert (fast[0] > 0).any()


@pytest.mark.parametrize("name", sorted(NAMED))
def test_descriptor_invariance(name):
    pts = Contour(NAMED[name]).resample(40).points
    d = delta_descriptor(pts)
    c, s = np.cos(0.8), np.sin(0.8)
    moved = pts @ np.array([[c, -s], [s, c]]).T * 2.5 + [30.0, -7.0]
    assert np.allclose(np.exp(1j * delta_descriptor(moved)), np.exp(1j * d))
    # mirroring negates every angle
    assert np.allclose(np.exp(1j * delta_descriptor(pts * [-1, 1])), np.exp(-1j * d))
    # a new start point permutes rows and columns
    shifted = delta_descriptor(np.roll(pts, -5, axis=0))
    assert np.allclose(np.exp(1j * shifted), np.exp(1j * np.roll(d, (-5, -5), axis=(0, 1))))


def test_reflected_fragment_is_found_reversed():
    pts = Contour(NAMED["shirt"]).resample(60).points
    # a query made of the shirt's points 10..39 mirrored (a folded-over flap runs
    # backwards along the folded outline), closed by a straight stretch
    piece = pts[10:40] * [-1, 1]
    query = np.vstack([piece[::-1], np.linspace(piece[0], piece[-1], 12)[1:-1]])
    pm = partial_matches(query, pts, max_cost=0.05, min_length=8)
    assert len(pm) > 0
    best = int(np.argmax(pm.length))
    assert pm.reversed[best]
    qi, pi = pm.pairs(best)
    # every matched query point is the mirror of its prototype point
    assert np.allclose(query[qi], pts[pi] * [-1, 1], atol=1e-9)
    assert pm.length[best] >= 25


def test_partial_matches_rejects_bad_shapes():
    with pytest.raises(ValueError, match="query must be"):
        partial_matches(np.zeros((5, 3)), np.zeros((5, 2)))
    with pytest.raises(ValueError, match="step must be"):
        delta_descriptor(np.zeros((3, 2)), step=3)
    d = delta_descriptor(np.random.default_rng(0).normal(size=(10, 2)))
    with pytest.raises(ValueError, match="min_length"):
        longest_matches(d, d, min_length=12)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_suppression_kernel_matches_the_plain_definition(seed):
    from garment_perception.shape.delta import _suppress, _suppress_reference

    rng = np.random.default_rng(seed)
    k, n, m = 80, 40, 35
    qa, b = rng.integers(0, n, k), rng.integers(0, m, k)
    r, rev = rng.integers(3, 15, k), rng.random(k) < 0.5
    fast = _suppress(qa, b, r, rev, n, m, 0.5, 30)
    slow = _suppress_reference(qa, b, r, rev, n, m, 0.5, 30)
    assert np.array_equal(fast, slow) and 0 < len(fast) <= 30
