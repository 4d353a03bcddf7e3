import numpy as np
import pytest

from garment_perception.datasets.synthetic import garment_outline
from garment_perception.errors import DatasetError
from garment_perception.geometry import Contour
from garment_perception.recognition import (
    PrototypeSet,
    cost_matrix,
    load_prototypes,
    select_prototypes,
)

KINDS = ("tshirt", "trousers", "skirt")


def outlines(kind, n, seed):
    rng = np.random.default_rng(seed)
    return [Contour(garment_outline(kind, rng=rng) * 150) for _ in range(n)]


def small_set():
    contours, labels = [], []
    for k, kind in enumerate(KINDS):
        contours += outlines(kind, 2, seed=k)
        labels += [kind] * 2
    return PrototypeSet(tuple(labels), tuple(contours), tuple(f"s{i}" for i in range(6)),
                        n_points=40, threshold=0.2, info={"note": "test"})


def test_a_set_survives_saving_and_loading(tmp_path):
    ps = small_set()
    back = load_prototypes(ps.save(tmp_path / "p.npz"))
    assert back.labels == ps.labels and back.sources == ps.sources
    assert back.threshold == 0.2 and back.info == {"note": "test"} and back.n_points == 40
    for a, b in zip(ps.contours, back.contours, strict=True):
        assert np.allclose(a.points, b.points, atol=1e-3)  # stored as float32


def test_a_file_that_is_not_a_set_is_refused(tmp_path):
    (tmp_path / "x.npz").write_bytes(b"not a zip")
    with pytest.raises(DatasetError, match="not a prototype set"):
        load_prototypes(tmp_path / "x.npz")
    np.savez(tmp_path / "y.npz", header=np.array('{"format": "other"}'))
    with pytest.raises(DatasetError, match="unknown prototype format"):
        load_prototypes(tmp_path / "y.npz")


def test_bad_sets_are_refused():
    with pytest.raises(ValueError, match="same length"):
        PrototypeSet(("a",), (), ())
    with pytest.raises(ValueError, match="at least one"):
        PrototypeSet((), (), ())


def test_the_cost_matrix_is_symmetric_and_separates_types():
    shapes = outlines("tshirt", 3, 0) + outlines("trousers", 3, 1)
    c = cost_matrix(shapes, n_points=40)
    assert np.allclose(c, c.T) and np.all(np.diag(c) == 0)
    within = (c[:3, :3].sum() + c[3:, 3:].sum()) / 12
    assert within < c[:3, 3:].mean()


def test_k_medoids_finds_the_clusters_and_the_silhouette_picks_k():
    rng = np.random.default_rng(0)
    centres = np.array([[0, 0], [10, 0], [0, 10]])
    pts = np.concatenate([c + rng.normal(0, 0.5, (15, 2)) for c in centres])
    d = np.linalg.norm(pts[:, None] - pts[None], axis=-1)
    out = select_prototypes(d, k="auto", k_max=6)
    assert out["k"] == 3 and set(out["silhouette"]) == {2, 3, 4, 5, 6}
    assert sorted(m // 15 for m in out["medoids"]) == [0, 1, 2]
    assert select_prototypes(d, k=2)["k"] == 2
    assert select_prototypes(d[:2, :2])["k"] == 1  # too few to cluster
    with pytest.raises(ValueError, match="k must be"):
        select_prototypes(d, k=0)
