import numpy as np
import pytest

from garment_perception.errors import DegenerateContourError
from garment_perception.grammar import LAMBDA, PI, corner_turns, extract_primitives

LEGS = np.array([[0, 0], [0, 100], [30, 100], [40, 30], [50, 100], [80, 100], [80, 0]], float)


def _kinds(ps):
    return sorted(p.kind for p in ps.primitives)


def test_two_legs_have_a_crotch_pointing_up_and_hems_pointing_down():
    ps = extract_primitives(LEGS)
    (crotch,) = [p for p in ps.primitives if p.kind == LAMBDA]
    assert np.allclose(crotch.corners, [[40, 30]])
    assert abs(np.degrees(crotch.direction) + 90) < 1
    hems = [p for p in ps.primitives if p.kind == PI and p.centre[1] > 99]
    assert len(hems) == 2
    assert all(abs(np.degrees(h.direction) - 90) < 1 for h in hems)
    assert all(abs(h.width - 30) < 1e-6 for h in hems)


@pytest.mark.parametrize("angle", [0.4, 2.0, -2.7])
def test_primitives_do_not_change_when_the_outline_is_turned_and_scaled(angle):
    c, s = np.cos(angle), np.sin(angle)
    moved = 3.5 * LEGS @ np.array([[c, -s], [s, c]]).T + [500, -20]
    a, b = extract_primitives(LEGS), extract_primitives(moved)
    assert _kinds(a) == _kinds(b)
    turn = {p.kind: p.direction for p in a.primitives if p.kind == LAMBDA}
    turned = {p.kind: p.direction for p in b.primitives if p.kind == LAMBDA}
    diff = (turned[LAMBDA] - turn[LAMBDA] - angle + np.pi) % (2 * np.pi) - np.pi
    assert abs(diff) < 1e-6


def test_a_cut_corner_still_turns_by_its_whole_angle():
    # a square whose corner was cut into two 45-degree turns by the simplification
    cut = [[0, 0], [0, 98], [2, 100], [100, 100], [100, 0]]
    turns = np.degrees(corner_turns(cut, 20.0))  # a reach ten times the cut
    assert turns[1] > 80 and turns[2] > 80
    # the default reach (3 % of sqrt(area)) is longer than the 2.8 px cut: one corner
    ps = extract_primitives(cut, tolerance=0.001)
    assert sum(p.kind == PI for p in ps.primitives) == 4


def test_a_disc_has_no_primitives_and_a_flat_outline_is_an_error():
    t = np.linspace(0, 2 * np.pi, 200, endpoint=False)
    assert extract_primitives(np.c_[np.cos(t), np.sin(t)] * 80).primitives == ()
    with pytest.raises(DegenerateContourError):
        extract_primitives([[0, 0], [10, 0], [20, 0]])
