"""Canonical shapes shared by the tests: polygons (x, y), y down, and masks."""

import numpy as np

from garment_perception.datasets.synthetic import garment_outline, render_mask

SQUARE = np.array([[0, 0], [0, 40], [40, 40], [40, 0]], float)
L_SHAPE = np.array([[0, 0], [0, 60], [60, 60], [60, 40], [20, 40], [20, 0]], float)
# a U: two uprights joined at the bottom; the tips see each other only around the bend
U_SHAPE = np.array([[0, 0], [0, 60], [60, 60], [60, 0], [45, 0], [45, 45], [15, 45],
                    [15, 0]], float)
SHIRT = garment_outline("tshirt", rng=np.random.default_rng(3)) * 60
TROUSERS = garment_outline("trousers", rng=np.random.default_rng(4)) * 60
COLLINEAR = np.array([[0, 0], [1, 1], [2, 2], [3, 3]], float)
DUPLICATES = np.array([[5, 5], [5, 5], [5, 5]], float)

NAMED = {"square": SQUARE, "L": L_SHAPE, "U": U_SHAPE, "shirt": SHIRT, "trousers": TROUSERS}


def mask_of(polygon, size=200):
    """The polygon filled into a size x size mask."""
    return render_mask(polygon, size=size, margin=10)


def disc_mask(size=64, radius=20, centre=None):
    """A filled circle."""
    cy, cx = centre or (size / 2, size / 2)
    yy, xx = np.mgrid[:size, :size]
    return (xx - cx) ** 2 + (yy - cy) ** 2 <= radius**2


def garment_points(kind, seed, *, jitter=0.0):
    """A generated garment outline (x, y) in pixels, upright, optionally stretched and
    nudged (``jitter``: relative spread), as real garments vary."""
    rng = np.random.default_rng(seed)
    pts = garment_outline(kind, rng=rng)
    if jitter:
        pts = pts * rng.uniform(1 - jitter, 1 + jitter, 2)
        pts = pts + rng.normal(scale=jitter / 5, size=pts.shape)
    return pts * 150 + 400
