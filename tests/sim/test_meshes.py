import numpy as np
import pytest
import shapely

from garment_perception.datasets.synthetic import garment_outline
from garment_perception.sim.meshes import (
    GARMENT_OPENINGS,
    garment_mesh,
    garment_openings,
    panel_mesh,
)


def outline_of(kind, seed=0):
    return garment_outline(kind, rng=np.random.default_rng(seed)) * [1.0, -1.0] * 0.5


def edge_use(triangles):
    half = np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]])
    keys, counts = np.unique(np.sort(half, axis=1), axis=0, return_counts=True)
    return half, keys, counts


@pytest.mark.parametrize("kind", sorted(GARMENT_OPENINGS))
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_panel_mesh_tiles_the_outline_exactly(kind, seed):
    poly = outline_of(kind, seed)
    pts, tri, owner = panel_mesh(poly, spacing=0.03)
    a, b, c = (pts[tri[:, k]] for k in range(3))
    area = 0.5 * ((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0])
    assert (area > 0).all()  # counter-clockwise, no slivers
    assert area.sum() == pytest.approx(shapely.Polygon(poly).area, rel=1e-9)  # no gap/overlap
    assert len(owner) < len(pts)


@pytest.mark.parametrize("kind", sorted(GARMENT_OPENINGS))
def test_garment_mesh_is_a_manifold_shell_open_only_at_the_openings(kind):
    poly = outline_of(kind)
    openings = garment_openings(kind, len(poly))
    v, t, uv, panel = garment_mesh(poly, openings, spacing=0.03)
    half, keys, counts = edge_use(t)
    assert counts.max() == 2  # manifold
    # consistently oriented: an interior edge is walked once each way
    directed = {tuple(e) for e in half}
    for a, b in keys[counts == 2]:
        assert (a, b) in directed and (b, a) in directed
    # every boundary edge lies on an opening of the outline
    segments = [shapely.LineString([poly[i], poly[(i + 1) % len(poly)]]) for i in openings]
    for a, b in keys[counts == 1]:
        mid = shapely.Point((v[a, :2] + v[b, :2]) / 2)
        assert min(s.distance(mid) for s in segments) < 1e-9
    assert (panel == 0).sum() == (panel == 1).sum()
    assert uv.min() >= 0 and uv.max() <= 1


def test_garment_mesh_faces_outwards():
    v, t, uv, panel = garment_mesh(outline_of("skirt"), [0, 2], spacing=0.05)
    n = np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]])
    assert (n[panel == 0, 2] > 0).all() and (n[panel == 1, 2] < 0).all()


def test_bad_arguments():
    with pytest.raises(ValueError, match="kind"):
        garment_openings("towel", 4)
    with pytest.raises(ValueError, match="spacing"):
        panel_mesh([[0, 0], [1, 0], [0, 1]], spacing=0)
    with pytest.raises(ValueError, match="outline"):
        garment_mesh([[0, 0], [1, 0]], [0])


@pytest.mark.parametrize(("seed", "spacing"), [(1, 0.03), (8, 0.035), (58, 0.035)])
def test_a_chord_at_the_armpit_does_not_make_the_shell_non_manifold(seed, spacing):
    from garment_perception.sim.scene import garment_pattern

    v, t, *_ = garment_pattern("tshirt", np.random.default_rng(seed), spacing)
    assert edge_use(t)[2].max() == 2
