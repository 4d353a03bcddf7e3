from dataclasses import replace

import numpy as np

from garment_perception.towel.indicators import (
    diagonal_angle_indicator,
    fold_profile_indicator,
    folding_axes,
    hem_axes,
    hidden_sides_at_grasp,
    inclination_indicator,
    length_indicator,
    outline_indicator,
    parallel_side_chains,
    parallel_sides_indicator,
    unmirrored_indicator,
)
from garment_perception.towel.layers import Layer
from garment_perception.towel.topology import Chain


def test_indicators_read_the_report_s_geometry():
    steep = Chain(0, 1, (0,), 100.0, "right", np.radians(60), True)
    shallow = Chain(0, 2, (1,), 160.0, "left", np.radians(30), True)
    assert diagonal_angle_indicator(steep, shallow) == 1.0
    assert diagonal_angle_indicator(shallow, steep) == -1.0
    assert diagonal_angle_indicator(steep, None) == 0.0
    # two chains at G, the first on the lower side's image side; rows = configurations
    lengths, on_lower = np.array([80.0, 200.0]), np.array([True, False])
    names = np.array([[0, 1], [1, 0], [2, 2], [0, 0]])  # indices into NAMES_AT_GRASP
    # the shortest "upper" lies on the lower side's side in rows 0 and 3: inclined apart
    assert inclination_indicator(lengths, on_lower, names).tolist() == [-1, 1, 0, -1]
    # row 1 has each side on its own half; row 0 has both mirrored
    assert unmirrored_indicator(on_lower, names).tolist() == [-1, 1, 0, 0]
    assert length_indicator(lengths, names).tolist() == [1, -1, 0, 0]
    assert outline_indicator(np.array([True, False]), names).tolist() == [0, 0, 0, 0]
    assert outline_indicator(np.array([True, True]), names).tolist() == [1, 1, -1, 1]


def test_parallel_sides_reads_only_a_towel_that_shows_itself_flat():
    lower = Chain(5, 6, (0,), 100.0, "left", 0.5, True, np.radians(-90.0))
    other = Chain(5, 7, (1,), 150.0, "right", 0.5, True, np.radians(180.0))
    headings = np.radians([90.0, 20.0])  # against the lower side; against neither
    names = np.array([[0, 1], [0, 2], [2, 2], [1, 2]])  # indices into NAMES_AT_GRASP
    tol = np.radians(3.0)
    assert parallel_sides_indicator(headings, lower, other, names,
                                    tolerance=tol).tolist() == [0, 1, -1, -1]
    # the sides at L not at a right angle: a sagging cloth, nothing is read
    bent = Chain(5, 7, (1,), 150.0, "right", 0.5, True, np.radians(160.0))
    assert not parallel_sides_indicator(headings, lower, bent, names, tolerance=tol).any()
    # nothing at G runs against a side at L, directly or mirrored: nothing is read
    assert not parallel_sides_indicator(np.radians([60.0, 20.0]), lower, other, names,
                                        tolerance=tol).any()


def test_parallel_side_chains_run_against_a_side_at_l_directly_or_mirrored():
    lower = Chain(5, 6, (0,), 100.0, "left", 0.5, True, np.radians(-90.0))
    other = Chain(5, 7, (1,), 150.0, "right", 0.5, True, np.radians(180.0))
    # against the lower side; against the other side once mirrored in the first (60
    # degrees); against neither
    headings = np.radians([60.0, 0.0, 20.0])
    tol = np.radians(3.0)
    assert parallel_side_chains(headings, lower, other, tolerance=tol).tolist() == [
        False, True, False]
    assert parallel_side_chains(np.radians([90.0, 20.0]), lower, other,
                                tolerance=tol).tolist() == [True, False]
    assert parallel_side_chains(np.radians([90.0, 30.0, 150.0]), lower, other, tolerance=tol,
                                mirrored=False).tolist() == [True, False, False]


def test_hems_inside_the_outline_that_run_against_a_side_at_l_are_no_folding_axes():
    # hanging straight down from G (heading 90 degrees), the sides at L going up-left
    # and up-right; chains at G holding edges 10 to 15, all but 10 and 14 shared by two
    # layers
    lower = Chain(5, 6, (0,), 100.0, "left", 0.8, True, np.radians(-135.0))
    other = Chain(5, 7, (1,), 150.0, "right", 0.8, True, np.radians(-45.0))
    headings = [40.0, 45.0, 70.0, 100.0, 117.5, 135.0]
    chains_g = tuple(Chain(0, 1 + i, (10 + i,), 100.0, "left", 0.5, i in (0, 5),
                           np.radians(h)) for i, h in enumerate(headings))
    axes = {e: (0, 1) for e in (11, 12, 13, 15)}
    kw = {"diagonal": np.radians(90.0), "tolerance": np.radians(3.0)}
    # inside the outline: 45 runs against the lower side, 100 mirrored in 117.5 against
    # the other one (hems); 70 runs against neither; 135 runs against the other side
    # but on the outline, where a fold may lie along a side
    assert hem_axes(axes, chains_g, (lower, other), **kw) == {11, 13}
    assert hem_axes(axes, chains_g, (lower, other), mirrored=False, **kw) == {11}
    # the sides at L not at a right angle: nothing is shown, every axis stays
    bent = replace(other, heading=np.radians(-25.0))
    assert hem_axes(axes, chains_g, (lower, bent), **kw) == frozenset()


def test_chains_at_g_are_folds_when_no_side_at_g_shows_on_a_flat_towel():
    # hanging straight down from G to L 300 px below, the sides at L going up-left and
    # up-right (the rectangle's are 212 px long): a side at G would leave G at 45 or 135
    # degrees (or mirrored in a fold through G)
    diagonal = np.array([0.0, 300.0])
    lower = Chain(5, 6, (0,), 100.0, "left", 0.8, True, np.radians(-135.0))
    other = Chain(5, 7, (1,), 150.0, "right", 0.8, True, np.radians(-45.0))
    folded = tuple(Chain(0, 1 + i, (10 + i,), 100.0, "left", 0.5, True, np.radians(h))
                   for i, h in enumerate([60.0, 110.0]))
    kw = {"straight": True, "tolerance": np.radians(3.0)}
    assert hidden_sides_at_grasp(folded, (lower, other), diagonal, **kw) == {10, 11}
    # a side in view (130 mirrored in 87.5 runs against the lower side; or directly)
    for h in (87.5, 45.0):
        seen = (*folded[:1], replace(folded[1], heading=np.radians(h)),
                Chain(0, 3, (12,), 100.0, "left", 0.5, True, np.radians(130.0)))
        assert not hidden_sides_at_grasp(seen, (lower, other), diagonal, **kw)
    # a side labelled a hem
    assert not hidden_sides_at_grasp(folded, (lower, other), diagonal,
                                     hems=frozenset({11}), **kw)
    # no flat rectangle: bent chains, no right angle at L, a side at L longer than the
    # rectangle's
    assert not hidden_sides_at_grasp(folded, (lower, other), diagonal, straight=False,
                                     tolerance=kw["tolerance"])
    bent = replace(other, heading=np.radians(-25.0))
    assert not hidden_sides_at_grasp(folded, (lower, bent), diagonal, **kw)
    assert not hidden_sides_at_grasp(folded, (lower, replace(other, length=230.0)),
                                     diagonal, **kw)


def test_the_fold_profile_reads_a_chain_the_cloth_bends_away_at_as_a_fold():
    rises = np.array([0.004, 0.0, np.nan])  # fold-like, hem-like, not measured
    names = np.array([[2, 0, 1], [0, 2, 1], [2, 2, 2], [0, 1, 2]])  # NAMES_AT_GRASP
    got = fold_profile_indicator(rises, names, rise=0.001)
    f = np.tanh(3.0)  # the evidence of the first; the second's is -tanh(1)
    assert np.allclose(got, [(f + np.tanh(1)) / 3, (-f - np.tanh(1)) / 3,
                             (f - np.tanh(1)) / 3, (-f + np.tanh(1)) / 3])
    assert got[0] == got.max()  # the bent chain a fold, the flat one a side
    assert not fold_profile_indicator(np.zeros(0), np.zeros((4, 0), int), rise=0.001).any()


def test_folding_axes_are_edges_two_layers_share():
    layers = [Layer((0, 1, 2), (10, 11, 12)), Layer((3, 1, 2), (13, 11, 14))]
    assert folding_axes(layers) == {11: (0, 1)}
