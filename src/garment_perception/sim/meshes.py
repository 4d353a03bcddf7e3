"""Triangle meshes of cloth patterns, with their flat pattern coordinates."""

from __future__ import annotations

import numpy as np

__all__ = ["GARMENT_OPENINGS", "garment_mesh", "garment_openings", "panel_mesh",
           "rectangle_mesh"]


def rectangle_mesh(width: float, height: float, *, nx: int, ny: int):
    """Build a flat rectangle (a towel) as a regular triangle grid in the z = 0 plane.

    Parameters
    ----------
    width, height : float
        Size in metres along x and y.
    nx, ny : int
        Number of cells along x and y (at least 1 each).

    Returns
    -------
    vertices : ndarray of shape ((nx + 1) * (ny + 1), 3), float64
        Positions ``(x, y, 0)`` in metres, x from 0 to ``width``, y from 0 to ``height``.
    triangles : ndarray of shape (2 * nx * ny, 3), int64
        Vertex indices, counter-clockwise seen from +z (the front side).
    uv : ndarray of shape ((nx + 1) * (ny + 1), 2), float64
        Each vertex's place on the unfolded pattern, ``(x / width, y / height)`` in [0, 1].

    Examples
    --------
    >>> v, t, uv = rectangle_mesh(0.5, 0.3, nx=2, ny=1)
    >>> v.shape, t.shape, uv.max(axis=0).tolist()
    ((6, 3), (4, 3), [1.0, 1.0])
    """
    if not (width > 0 and height > 0):
        raise ValueError(f"width and height must be positive, got {width!r}, {height!r}")
    for name, n in (("nx", nx), ("ny", ny)):
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
            raise ValueError(f"{name} must be an integer >= 1, got {n!r}")
    u, v = np.meshgrid(np.linspace(0.0, 1.0, nx + 1), np.linspace(0.0, 1.0, ny + 1))
    uv = np.column_stack([u.ravel(), v.ravel()])
    vertices = np.column_stack([uv[:, 0] * width, uv[:, 1] * height, np.zeros(len(uv))])
    i, j = np.meshgrid(np.arange(nx), np.arange(ny))
    a = (j * (nx + 1) + i).ravel()  # lower-left corner of each cell
    b, c, d = a + 1, a + nx + 2, a + nx + 1
    # seen from +z with x right and y up, a-b-c and a-c-d run counter-clockwise
    triangles = np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])])
    return vertices, triangles.astype(np.int64), uv


# Which outline edges of :func:`garment_outline` are openings (left unsewn): edge i joins
# vertex i to vertex i + 1 (mod N). Every other edge is a seam joining front and back.
GARMENT_OPENINGS = {
    "tshirt": (0, 1, 4, 10),  # neck (2 edges), right cuff, left cuff
    "longsleeve": (0, 1, 4, 10),
    "trousers": (2, 5),  # right and left leg hems (the waist is the last edge, see below)
    "shorts": (2, 5),
    "skirt": (0, 2),  # waist, hem
}


def garment_openings(kind: str, n_vertices: int) -> tuple[int, ...]:
    """Outline edges left open for a garment kind (waist, hems, cuffs, neck).

    Parameters
    ----------
    kind : str
        A garment kind of :data:`GARMENT_OPENINGS`.
    n_vertices : int
        Vertices of the outline.

    Returns
    -------
    tuple of int
        Edge indices; edge i joins outline vertices i and i + 1.
    """
    if kind not in GARMENT_OPENINGS:
        raise ValueError(f"kind must be one of {sorted(GARMENT_OPENINGS)}, got {kind!r}")
    openings = GARMENT_OPENINGS[kind]
    if kind in ("tshirt", "longsleeve"):  # the body's hem is the edge between the halves
        openings = openings + (n_vertices // 2 + 1,)
    if kind in ("trousers", "shorts"):  # the waist closes the outline
        openings = openings + (n_vertices - 1,)
    return openings


def panel_mesh(outline, *, spacing: float):
    """Triangulate a flat polygonal panel with near-equilateral triangles.

    Boundary points are spaced ``spacing`` apart along each edge (the outline's vertices
    kept), interior points lie on a hexagonal lattice, and Qhull's Delaunay triangulation
    (SciPy) joins them; triangles outside the outline are dropped.

    Parameters
    ----------
    outline : array_like of shape (N, 2)
        The panel's vertices, metres, any orientation, simple polygon.
    spacing : float
        Target edge length, metres.

    Returns
    -------
    points : ndarray of shape (P, 2), float64
        Boundary points first (in outline order), then interior points.
    triangles : ndarray of shape (T, 3), int64
        Counter-clockwise in the (x, y) plane with y up.
    boundary_edge : ndarray of shape (B,), int64
        For each of the first B points, the outline edge it lies on (a vertex belongs to
        the edge that starts at it).

    Notes
    -----
    O(P log P) for the triangulation; P grows as area / spacing^2.

    Examples
    --------
    >>> pts, tri, edge = panel_mesh([[0, 0], [0.2, 0], [0.2, 0.1], [0, 0.1]], spacing=0.05)
    >>> len(edge), tri.shape[1]
    (12, 3)
    """
    import shapely
    from scipy.spatial import Delaunay

    poly = np.asarray(outline, dtype=np.float64)
    if not spacing > 0:
        raise ValueError(f"spacing must be positive, got {spacing!r}")
    boundary, owner = [], []
    for i, (a, b) in enumerate(zip(poly, np.roll(poly, -1, axis=0), strict=True)):
        k = max(1, int(np.ceil(np.linalg.norm(b - a) / spacing)))
        t = np.arange(k)[:, None] / k
        boundary.append(a + t * (b - a))
        owner.append(np.full(k, i))
    boundary, owner = np.vstack(boundary), np.concatenate(owner)
    shape = shapely.Polygon(poly)
    lo, hi = poly.min(axis=0), poly.max(axis=0)
    row_step = spacing * np.sqrt(3) / 2
    ys = np.arange(lo[1] + row_step / 2, hi[1], row_step)
    lattice = [np.column_stack([np.arange(lo[0] + (r % 2) * spacing / 2, hi[0], spacing),
                                np.full_like(np.arange(lo[0] + (r % 2) * spacing / 2, hi[0],
                                                       spacing), y)])
               for r, y in enumerate(ys)]
    inner = np.vstack(lattice) if lattice else np.empty((0, 2))
    keep = shapely.contains_xy(shape, inner[:, 0], inner[:, 1])
    inner = inner[keep]
    far = shapely.distance(shape.exterior, shapely.points(inner)) > 0.45 * spacing
    points = np.vstack([boundary, inner[far]])
    tri = Delaunay(points).simplices.astype(np.int64)
    # keep a triangle when its centroid and its edge midpoints are in the panel: a
    # triangle bridging a notch (the neck's V) has an edge midpoint outside
    grown = shape.buffer(1e-9 * spacing)
    corners = points[tri]
    tests = [corners.mean(axis=1)] + [(corners[:, k] + corners[:, (k + 1) % 3]) / 2
                                     for k in range(3)]
    inside = np.logical_and.reduce([shapely.contains_xy(grown, p[:, 0], p[:, 1])
                                    for p in tests])
    a, b, c = (corners[:, k] for k in range(3))
    cross = (b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0]
    flat = np.abs(cross) < 1e-3 * spacing**2  # Qhull's slivers along a straight edge
    tri = np.where((cross < 0)[:, None], tri[:, ::-1], tri)[inside & ~flat]
    return points, tri, owner


def garment_mesh(outline, openings, *, spacing: float = 0.025, gap: float = 0.01):
    """Sew a front and a back panel cut from one outline into a garment mesh.

    The two panels lie flat, ``gap`` apart (front at z = +gap/2), and share their boundary
    vertices along every outline edge that is not an opening, so the garment is a closed
    shell with holes at the neck, cuffs, waist and hems.

    Parameters
    ----------
    outline : array_like of shape (N, 2)
        The garment's outline in metres, x right, y up (the front seen from outside),
        either orientation.
    openings : iterable of int
        Outline edges left unsewn (edge i joins vertices i and i + 1).
    spacing : float
        Target triangle edge length, metres.
    gap : float
        Initial distance between the panels, metres.

    Returns
    -------
    vertices : ndarray of shape (V, 3), float64
    triangles : ndarray of shape (T, 3), int64
        Counter-clockwise seen from outside the garment.
    uv : ndarray of shape (V, 2), float64
        Each vertex's place on the pattern, the outline's bounding box mapped to [0, 1].
    panel : ndarray of shape (T,), int8
        0 for front-panel triangles, 1 for back-panel ones.

    Examples
    --------
    >>> square = [[0, 0], [0.3, 0], [0.3, 0.3], [0, 0.3]]
    >>> v, t, uv, panel = garment_mesh(square, openings=[2], spacing=0.05)
    >>> int((panel == 0).sum()) == int((panel == 1).sum())
    True
    """
    poly = np.asarray(outline, dtype=np.float64)
    if poly.ndim != 2 or poly.shape[1] != 2 or len(poly) < 3:
        raise ValueError(f"outline must be (N >= 3, 2), got shape {poly.shape}")
    openings = [int(i) % len(poly) for i in openings]
    if _signed_area_up(poly) < 0:  # work counter-clockwise with y up
        poly = poly[::-1]
        openings = [(len(poly) - 2 - i) % len(poly) for i in openings]  # edges renumbered
    points, tri, owner = panel_mesh(poly, spacing=spacing)
    n, b = len(points), len(owner)
    open_edges = set(openings)
    on_open = np.array([owner[i] in open_edges
                        and not _is_outline_vertex(points[i], poly) for i in range(b)])
    # a corner where an opening meets a seam stays shared; inside an opening, duplicated
    sewn = np.ones(n, dtype=bool)
    sewn[:b] = ~on_open
    sewn[b:] = False
    # an inner edge of the panel between two sewn boundary points (a chord at a concave
    # corner) would be shared by four triangles once the panels are sewn: unsew one end
    edges = np.sort(np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]]), axis=1)
    keys, uses = np.unique(edges, axis=0, return_counts=True)
    for i, j in keys[uses == 2]:
        if j < b and sewn[i] and sewn[j]:
            sewn[j] = False
    n_back_only = int((~sewn).sum())
    back_index = np.arange(n)  # the back panel's vertex for each front-panel point
    back_index[~sewn] = n + np.arange(n_back_only)
    front = np.column_stack([points, np.full(n, gap / 2)])
    front[sewn, 2] = 0.0
    back_only = np.flatnonzero(back_index >= n)
    back = np.column_stack([points[back_only], np.full(n_back_only, -gap / 2)])
    vertices = np.vstack([front, back])
    triangles = np.vstack([tri, back_index[tri][:, ::-1]])
    lo, hi = poly.min(axis=0), poly.max(axis=0)
    uv_pts = (points - lo) / (hi - lo)
    uv = np.vstack([uv_pts, uv_pts[back_only]])
    panel = np.concatenate([np.zeros(len(tri), np.int8), np.ones(len(tri), np.int8)])
    return vertices, triangles, uv, panel


def _signed_area_up(poly) -> float:
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def _is_outline_vertex(point, poly) -> bool:
    return bool(np.min(np.linalg.norm(poly - point, axis=1)) < 1e-12)
