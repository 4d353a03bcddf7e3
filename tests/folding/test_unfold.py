import dataclasses

import numpy as np
import pytest

from garment_perception.errors import GarmentPerceptionError, InvalidDepthError
from garment_perception.folding import detect_fold, height_above_table, unfolding_move
from garment_perception.geometry import Contour
from garment_perception.recognition.prototypes import PrototypeSet
from garment_perception.sim.flat import simulate_folded
from garment_perception.sim.render import render

TABLE = np.array([[-3, -3, 0], [3, -3, 0], [3, 3, 0], [-3, 3, 0]], float)


@pytest.fixture(scope="module")
def folded_scene():
    """A T-shirt folded once by exact geometry, rendered over a table, with its pattern."""
    scene = simulate_folded(2, garment="tshirt", folds=1)
    n, cam = len(scene.vertices), scene.camera
    triangles = np.vstack([scene.triangles, [[n, n + 1, n + 2], [n, n + 2, n + 3]]])
    r = render(np.vstack([scene.vertices, TABLE]), triangles, cam.K, width=cam.width,
               height=cam.height, camera_from_world=cam.camera_from_world)
    cloth = (r.triangle >= 0) & (r.triangle < len(scene.triangles))
    outline = np.asarray(scene.params["outline"])
    flat, _ = cam.project(np.column_stack([outline, np.full(len(outline),
                                                            scene.params["thickness"])]))
    prototypes = PrototypeSet(("tshirt",), (Contour(flat),), ("pattern",))
    return scene, r, cloth, prototypes


def _raised_at(scene, rendering, pixel):
    """Whether the cloth seen at a pixel is a layer laid over (above one thickness)."""
    x, y = np.round(pixel).astype(int)
    tri = rendering.triangle[y, x]
    assert 0 <= tri < len(scene.triangles), "the pixel shows no cloth"
    return scene.vertices[scene.triangles[tri], 2].mean() > 1.5 * scene.params["thickness"]


def test_height_above_table_sees_one_and_two_layers(folded_scene):
    scene, r, cloth, _ = folded_scene
    h = height_above_table(r.depth, cloth)
    t = scene.params["thickness"]
    assert abs(np.nanmedian(h[~cloth])) < 1e-6
    assert np.nanmax(h[cloth]) > 2.5 * t  # the flap: above the layer under it


def test_move_grasps_the_flap_and_depth_overrules_a_wrong_reading(folded_scene):
    scene, r, cloth, prototypes = folded_scene
    found = detect_fold(cloth, prototypes)
    assert found.folded
    move = unfolding_move(found, depth=r.depth, K=scene.camera.K)
    assert move.flap_on_top == "as detected" and move.support > 0.2
    assert _raised_at(scene, r, move.grasp)
    assert move.grasp_3d is not None and move.grasp_3d[2] > 0
    # grasp and place are mirror images across the fold line in the image
    mid = (move.grasp + move.place) / 2
    a, b = move.axis
    cross = (b - a)[0] * (mid - a)[1] - (b - a)[1] * (mid - a)[0]
    assert abs(cross) / np.hypot(*(b - a)) < 1e-6
    # the outline reading turned the other way round: depth puts the flap back on top
    wrong = dataclasses.replace(found, flap_region=found.base_region,
                                base_region=found.flap_region)
    fixed = unfolding_move(wrong, depth=r.depth)
    assert fixed.flap_on_top == "swapped"
    assert _raised_at(scene, r, fixed.grasp)
    # without depth the outline's reading is all there is
    assert unfolding_move(found).flap_on_top == "unknown"


def test_unfolding_needs_a_fold_and_a_table(folded_scene):
    scene, r, cloth, prototypes = folded_scene
    flat = detect_fold(prototypes.contours[0], prototypes)
    with pytest.raises(GarmentPerceptionError, match="no fold to undo"):
        unfolding_move(flat)
    with pytest.raises(InvalidDepthError, match="no valid pixel"):
        height_above_table(np.full(cloth.shape, np.nan, np.float32), cloth)
    only_cloth = np.where(cloth, r.depth, np.nan).astype(np.float32)
    with pytest.raises(InvalidDepthError, match="table pixels"):
        height_above_table(only_cloth, cloth)
