import numpy as np

from garment_perception.towel.indicators import (
    diagonal_angle_indicator,
    folding_axes,
    inclination_indicator,
    length_indicator,
    outline_indicator,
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


def test_folding_axes_are_edges_two_layers_share():
    layers = [Layer((0, 1, 2), (10, 11, 12)), Layer((3, 1, 2), (13, 11, 14))]
    assert folding_axes(layers) == {11: (0, 1)}
