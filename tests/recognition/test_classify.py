import json

import numpy as np
import pytest

from garment_perception.datasets.synthetic import garment_outline, render_mask
from garment_perception.errors import BadImageError, EmptyMaskError
from garment_perception.geometry import Contour
from garment_perception.recognition import PrototypeSet, classify

KINDS = ("tshirt", "longsleeve", "trousers", "shorts", "skirt")


def prototype_set(threshold=float("inf")):
    rng = np.random.default_rng(0)
    contours, labels = [], []
    for kind in KINDS:
        for _ in range(3):
            contours.append(Contour(garment_outline(kind, rng=rng) * 200))
            labels.append(kind)
    return PrototypeSet(tuple(labels), tuple(contours), tuple(map(str, range(15))),
                        n_points=60, threshold=threshold)


@pytest.fixture(scope="module")
def protos():
    return prototype_set()


def test_new_garments_of_each_type_are_recognised(protos):
    rng = np.random.default_rng(42)
    right = 0
    for kind in KINDS:
        for _ in range(4):
            r = classify(Contour(garment_outline(kind, rng=rng) * 180), protos)
            right += r.label == kind
    assert right >= 18  # of 20


def test_the_result_is_invariant_to_pose_and_mirror(protos):
    shape = Contour(garment_outline("trousers", rng=np.random.default_rng(7)) * 150)
    a = classify(shape, protos)
    b = classify(shape.mirrored().transformed(rotation=1.1, scale=2.5), protos)
    assert a.label == b.label == "trousers"
    assert abs(a.cost - b.cost) < 0.03
    assert b.mirrored != a.mirrored


def test_the_result_has_a_ranking_and_correspondences(protos):
    r = classify(Contour(garment_outline("skirt", rng=np.random.default_rng(1)) * 150),
                 protos)
    assert list(r.ranking)[0] == r.label and len(r.ranking) == len(KINDS)
    assert list(r.ranking.values()) == sorted(r.ranking.values())
    assert len(r.pairs) > 30 and r.points.shape == (60, 2)
    d = r.to_dict()
    json.dumps(d)
    assert d["label"] == r.label and len(d["correspondences"]) == len(r.pairs)


def test_a_shape_far_from_every_prototype_is_unknown():
    star = np.array([[np.cos(t) * (1 + 0.8 * (k % 2)), np.sin(t) * (1 + 0.8 * (k % 2))]
                     for k, t in enumerate(np.linspace(0, 2 * np.pi, 24, endpoint=False))])
    protos = prototype_set(threshold=0.12)
    r = classify(Contour(star * 100), protos)
    assert r.label == "unknown" and not r.known and r.best_type in KINDS
    shirt = classify(Contour(garment_outline("tshirt", rng=np.random.default_rng(5)) * 99),
                     protos)
    assert shirt.known


def test_masks_and_photos_go_in_as_well(protos):
    mask = render_mask(garment_outline("shorts", rng=np.random.default_rng(3)), size=200)
    assert classify(mask, protos).label == "shorts"
    photo = np.where(mask[:, :, None], [200, 30, 30], [40, 40, 40]).astype(np.uint8)
    assert classify(photo, protos).label == "shorts"


def test_bad_input_is_refused(protos):
    with pytest.raises(EmptyMaskError):
        classify(np.zeros((50, 50), bool), protos)
    with pytest.raises(BadImageError, match="expected a Contour"):
        classify(np.zeros((50, 50), np.float32), protos)
