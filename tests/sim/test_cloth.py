"""Tests of the optional physics extra (skipped without it); coarse meshes keep them short."""

import numpy as np
import pytest

pytest.importorskip("newton", reason="the [sim] extra (physics engine) is not installed")

from garment_perception.errors import SimulationError  # noqa: E402
from garment_perception.sim.cloth import ClothSimulation, Material  # noqa: E402
from garment_perception.sim.dataset import simulate_sample  # noqa: E402
from garment_perception.sim.meshes import rectangle_mesh  # noqa: E402


def hanging_towel():
    rest, tri, uv = rectangle_mesh(0.4, 0.25, nx=8, ny=5)
    start = rest + [0.0, 0.0, 1.0]
    sim = ClothSimulation(rest, tri, Material(), start=start)
    sim.grasp("right", start[0])
    sim.move({"right": start[0] + [0.0, 0.0, 0.5]}, speed=0.5)
    return sim, uv


def test_a_towel_held_by_a_corner_hangs_with_the_opposite_corner_lowest():
    sim, uv = hanging_towel()
    sim.settle(max_seconds=6.0)
    q = sim.positions
    lowest = np.argmin(q[:, 2])
    assert np.linalg.norm(uv[lowest] - [1.0, 1.0]) < 0.3  # the diagonal hangs vertically
    assert sim.max_strain(away_from_grippers=True) < 0.1
    held = sim.grippers["right"].vertices
    np.testing.assert_allclose(q[held].mean(axis=0)[2], 1.5, atol=0.05)


def test_the_same_motion_gives_the_same_cloth():
    a, _ = hanging_towel()
    b, _ = hanging_towel()
    np.testing.assert_array_equal(a.positions, b.positions)


def test_an_impossible_settle_is_reported():
    sim, _ = hanging_towel()
    with pytest.raises(SimulationError, match="did not settle"):
        sim.settle(max_seconds=0.2, min_seconds=0.0, tolerance=1e-9)


def test_a_coarse_towel_sample_is_written_and_reproducible(tmp_path):
    options = {"variant": "corner", "cell": 0.1}
    a = simulate_sample("towel", 0, seed=7, out=tmp_path / "a", options=options)
    simulate_sample("towel", 0, seed=7, out=tmp_path / "b", options=options)
    assert "error" not in a, a
    for name in ("depth_mm.png", "mask.png", "edge_graph.json", "meta.json", "gt.npz"):
        assert (tmp_path / "a" / "0000" / name).is_file()
    assert (tmp_path / "a" / "0000" / "depth_mm.png").read_bytes() == (
        tmp_path / "b" / "0000" / "depth_mm.png").read_bytes()
    meta = a["meta"]
    assert meta["scenario"] == "towel-corner" and len(meta["landmarks"]) == 4
    assert meta["grippers"]["right"]["in_image"]
