import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from garment_perception.errors import EmptyMaskError, InvalidDepthError
from garment_perception.recognition.lowest_point import (
    LowestPoint,
    LowestPointStrategy,
    find_lowest_point,
)

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures" / "sim"


def test_lowest_point_of_a_mask():
    m = np.zeros((60, 40), bool)
    m[5:50, 10:30] = True
    m[50:55, 12] = True
    lp = find_lowest_point(mask=m, gripper=(20, 5))
    assert lp.pixel.tolist() == [12, 54] and lp.length == 49 and lp.unit == "px"


def test_lowest_point_in_3d_from_depth():
    K = np.array([[500.0, 0, 50], [0, 500, 50], [0, 0, 1]])
    d = np.zeros((100, 100), np.uint16)
    d[20:81, 40:61] = 1000  # a 61 px tall sheet 1 m away: 0.12 m between the row centres
    lp = find_lowest_point(depth=d, K=K)
    assert lp.unit == "m" and lp.pixel[1] == 80
    assert lp.length == pytest.approx(60 / 500, abs=1e-6)
    assert lp.point[2] == pytest.approx(1.0)
    tilted = find_lowest_point(depth=d, K=K, up=(0, 0, 1))  # "up" is away from the camera
    assert tilted.length == pytest.approx(0.0, abs=1e-6)


def test_a_wall_close_behind_is_not_the_garment_when_the_gripper_is_known():
    K = np.array([[500.0, 0, 50], [0, 500, 50], [0, 0, 1]])
    d = np.full((100, 100), 1150, np.uint16)  # a wall 15 cm behind, filling the view
    d[20:81, 40:61] = 1000
    for gripper in ((50, 20), (0.0, -0.06, 1.0)):  # a pixel, or a point in the camera frame
        lp = find_lowest_point(depth=d, K=K, gripper=gripper)
        assert lp.pixel[1] == 80 and lp.length == pytest.approx(0.12, abs=0.003)


def test_bad_observations_are_refused():
    with pytest.raises(ValueError, match="give a mask"):
        find_lowest_point()
    with pytest.raises(InvalidDepthError):
        find_lowest_point(depth=np.zeros((10, 10), np.uint16))
    with pytest.raises(EmptyMaskError):
        find_lowest_point(mask=np.zeros((10, 10), bool))


def test_the_strategy_stops_when_the_length_stops_growing():
    def seen(length):
        return LowestPoint(np.zeros(2), None, length, "m", np.zeros(2))

    s = LowestPointStrategy(min_gain=0.01)
    actions = [s.update(seen(L)) for L in (0.5, 0.62, 0.615)]
    assert [a.kind for a in actions] == ["regrasp-lowest", "regrasp-lowest", "spread"]
    assert actions[-1].width == 0.615
    capped = LowestPointStrategy(max_regrasps=1)
    assert [capped.update(seen(L)).kind for L in (0.3, 0.6)] == ["regrasp-lowest", "spread"]


def test_on_a_simulated_hanging_garment_the_lowest_point_is_the_lowest_vertex():
    sample = FIXTURES / "lowest-point-shorts-0003"
    meta = json.loads((sample / "meta.json").read_text())
    depth = cv2.imread(str(sample / "depth_mm.png"), cv2.IMREAD_UNCHANGED)
    K = np.array(meta["camera"]["K"])
    # the camera of the simulated scenes looks horizontally, so "up" is -y
    lp = find_lowest_point(depth=depth, K=K)
    gt = np.load(sample / "gt.npz")
    cam = np.asarray(meta["camera"]["camera_from_world"])
    v = gt["vertices"] @ cam[:3, :3].T + cam[:3, 3]
    lowest = v[np.argmax(v[:, 1])]  # y down in the camera frame
    assert np.linalg.norm(lp.point - lowest) < 0.02
