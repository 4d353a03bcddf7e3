import pytest

from garment_perception.bench.folding import run_fold_benchmark
from garment_perception.errors import DatasetError
from garment_perception.geometry import Contour

from tests.shapes import SHIRT, TROUSERS


def _garments():
    shirt, trousers = Contour(SHIRT * 2.5), Contour(TROUSERS * 2.5)
    return [{"file": "a", "type": "tshirt", "role": "prototype", "contour": shirt},
            {"file": "b", "type": "tshirt", "role": "second",
             "contour": shirt.transformed(scale=1.05)},
            {"file": "c", "type": "trousers", "role": "prototype", "contour": trousers},
            {"file": "d", "type": "trousers", "role": "second",
             "contour": trousers.transformed(scale=0.95)}]


@pytest.mark.parametrize("mode", ["same", "cross", "cross-many", "types"])
def test_every_mode_scores_every_fold(mode):
    r = run_fold_benchmark(_garments(), mode=mode, folds=2, seed=3, quiet=True)
    assert r["overall"]["folds"] == 4 and r["overall"]["errors"] == 0
    assert set(r["per_type"]) == {"tshirt", "trousers"}
    assert 0.0 <= r["overall"]["image_detected"] <= 1.0
    if mode in ("same", "types"):
        assert 0.0 <= r["overall"]["detected"] <= 1.0


def test_modes_and_listings_are_checked():
    with pytest.raises(ValueError, match="mode must be"):
        run_fold_benchmark(_garments(), mode="sideways", folds=1, quiet=True)
    lonely = [g for g in _garments() if g["role"] == "prototype"]
    with pytest.raises(DatasetError, match="no second garment"):
        run_fold_benchmark(lonely, mode="cross", folds=1, quiet=True)
