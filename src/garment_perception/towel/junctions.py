"""Joining classified edge pieces into longer edges and junctions (report section 3.2.1).

The front end finds pieces of edges, each of one direction category. Two pieces of the
same category are one edge when the upper end of one is near the lower end of the other;
they meet in a junction when both their upper (or both their lower) ends are near each
other; and the end of a piece near another piece of a different category makes a
junction there, splitting that piece. Edges that bend are split where their direction
category changes, so that every edge of the graph has one category.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from garment_perception.towel.graph import EdgeGraph, Junction, TowelEdge, direction_category

__all__ = ["link_edges", "split_by_direction"]


def _upper_first(pts: np.ndarray) -> np.ndarray:
    return pts if pts[0, 1] <= pts[-1, 1] else pts[::-1]


def _first_t_junction(edges: list, cats: list, join_distance: float):
    """Find the first edge end lying on the inside of an edge of another category.

    Every end against every segment at once: O(E S) in NumPy per call.
    Returns ``(edge index, segment index, point on it)`` or None.
    """
    if not edges:
        return None
    ends = np.array([e[k] for e in edges for k in (0, -1)])
    end_cat = np.repeat(np.arange(len(edges)), 2)
    seg_a = np.vstack([e[:-1] for e in edges])
    seg_b = np.vstack([e[1:] for e in edges])
    seg_edge = np.concatenate([np.full(len(e) - 1, i) for i, e in enumerate(edges)])
    seg_k = np.concatenate([np.arange(len(e) - 1) for e in edges])
    ab = seg_b - seg_a
    rel = ends[:, None, :] - seg_a[None, :, :]
    t = np.clip((rel * ab).sum(axis=2) / np.maximum((ab * ab).sum(axis=1), 1e-12), 0, 1)
    near = seg_a[None] + t[..., None] * ab[None]
    d = np.hypot(*(near - ends[:, None, :]).transpose(2, 0, 1))
    cat = np.array(cats)
    first = np.array([e[0] for e in edges])[seg_edge]
    last = np.array([e[-1] for e in edges])[seg_edge]
    inside = np.minimum(np.hypot(*(near - first[None]).transpose(2, 0, 1)),
                        np.hypot(*(near - last[None]).transpose(2, 0, 1))) > join_distance
    ok = (d <= join_distance) & inside & (cat[end_cat][:, None] != cat[seg_edge][None, :])
    hits = np.argwhere(ok)
    if not len(hits):
        return None
    i, s = hits[0]
    return int(seg_edge[s]), int(seg_k[s]), near[i, s]


def link_edges(pieces, *, join_distance: float = 8.0, tolerance: float = 20.0,
               grasp_pixel=None) -> EdgeGraph:
    """Join edge pieces of one direction category each into edges and junctions.

    Parameters
    ----------
    pieces : sequence of array_like of shape (K, 2)
        Polylines ``(x, y)`` in pixels, ``K >= 2`` (e.g. Douglas-Peucker runs of edge
        pixels of one Hough category).
    join_distance : float, default 8
        Pixels: ends (or an end and an edge) closer than this meet.
    tolerance : float, default 20
        Degrees, for :func:`~garment_perception.towel.graph.direction_category`.
    grasp_pixel : array_like of shape (2,), optional
        Recorded in the graph.

    Returns
    -------
    EdgeGraph
        Every edge of one category; junctions where ends meet (free ends get a junction
        of degree 1).

    Notes
    -----
    O(P^3) in the number of pieces for the joining in the worst case (P is some tens),
    O(P S) in NumPy per T-junction (S segments).

    Examples
    --------
    Two halves of one vertical edge and a horizontal edge ending on it:

    >>> g = link_edges([[[0, 0], [0, 50]], [[0, 52], [1, 100]], [[40, 70], [3, 70]]])
    >>> sorted(e.category() for e in g.edges), max(j.degree for j in g.junctions)
    (['horizontal', 'vertical', 'vertical'], 3)
    """
    edges = [_upper_first(np.asarray(p, dtype=np.float64).reshape(-1, 2)) for p in pieces]
    edges = [e for e in edges if len(e) >= 2 and np.hypot(*(e[-1] - e[0])) > 0]
    cats = [direction_category(e[0], e[-1], tolerance=tolerance) for e in edges]
    # same category, the upper end of one at the lower end of the other: one edge
    merged = True
    while merged:
        merged = False
        for i in range(len(edges)):
            for j in range(len(edges)):
                if i == j or cats[i] != cats[j]:
                    continue
                if np.hypot(*(edges[i][-1] - edges[j][0])) <= join_distance:
                    edges[i] = np.vstack([edges[i], edges[j][1:]])
                    del edges[j], cats[j]
                    merged = True
                    break
            if merged:
                break
    # an end near the inside of another edge of another category: split that edge there
    while True:
        hit = _first_t_junction(edges, cats, join_distance)
        if hit is None:
            break
        j, k, near = hit
        other = edges[j]
        edges[j] = np.vstack([other[: k + 1], near])
        edges.append(np.vstack([near, other[k + 1:]]))
        cats.append(cats[j])
    return _graph_from_polylines(edges, join_distance, grasp_pixel)


def _graph_from_polylines(polylines, join_distance: float, grasp_pixel=None) -> EdgeGraph:
    """Junctions from the polylines' ends, merged (single link) within ``join_distance``.

    A junction lies where the lines of its edges' end segments cross, when they cross
    at one point (:func:`_meeting_point`), and those edges are made to end there;
    otherwise at the mean of the ends. O(E^2) in NumPy for E polylines.
    """
    ends = np.array([p[k] for p in polylines for k in (0, -1)]).reshape(-1, 2)
    near = np.hypot(*(ends[:, None] - ends[None]).transpose(2, 0, 1)) <= join_distance
    _, label = connected_components(csr_matrix(near), directed=False)
    # junctions numbered in the order their first end comes
    ids = {v: i for i, v in enumerate(dict.fromkeys(label.tolist()))}
    junction_of = [ids[v] for v in label.tolist()]
    polylines = [np.array(p, dtype=np.float64) for p in polylines]
    junctions = []
    members_of: dict = {}
    for m, j in enumerate(junction_of):
        members_of.setdefault(j, []).append(m)
    for jid in range(len(ids)):
        members = members_of[jid]
        xy = ends[members].mean(axis=0)
        rays = [_end_ray(polylines[m // 2], m % 2) for m in members]
        apart = np.hypot(*(ends[members] - xy).T).max() > 1e-6  # ends that meet stay
        meet = _meeting_point(rays) if apart and \
            len({m // 2 for m in members}) == len(members) > 1 else None
        if meet is not None and np.hypot(*(meet - xy)) <= join_distance:
            xy = meet
            # the edges end where they meet (each end segment keeping its direction and
            # a pixel of length), so that they close round the faces they bound
            for m, (end, u) in zip(members, rays, strict=True):
                if (xy - end + u) @ u >= np.hypot(*u):
                    polylines[m // 2][-(m % 2)] = xy
        junctions.append(Junction(jid, xy, tuple(m // 2 for m in members)))
    edges = [TowelEdge(k, p, (junction_of[2 * k], junction_of[2 * k + 1]))
             for k, p in enumerate(polylines)]
    grasp = None if grasp_pixel is None else np.asarray(grasp_pixel, dtype=np.float64)
    return EdgeGraph(tuple(edges), tuple(junctions), grasp)


def _end_ray(polyline: np.ndarray, tail: int) -> tuple:
    """Return a polyline's end point and the direction of its end segment, pointing out."""
    a, b = (polyline[-1], polyline[-2]) if tail else (polyline[0], polyline[1])
    return a, a - b


def _meeting_point(rays: list, *, min_angle: float = 30.0, off: float = 1.5):
    """Return the point where the lines of the end segments meeting at a junction cross.

    The thinned outline rounds a corner, so the pieces' ends stop short of it and their
    mean lies inside it; the lines of their end segments still cross at it. The point
    nearest them all (least squares); None when the lines run within ``min_angle`` of
    one direction (they fix no point) or it lies more than ``off`` pixels from one of
    them (they do not meet in one point). O(k) for k segments.
    """
    normals = np.array([[-u[1], u[0]] for _, u in rays], dtype=np.float64)
    length = np.hypot(*normals.T)
    if np.any(length == 0):
        return None
    normals /= length[:, None]
    at = np.einsum("ij,ij->i", normals, [a for a, _ in rays])
    A = normals.T @ normals
    # two lines at angle t: eigenvalues 1 -+ cos t
    if np.linalg.eigvalsh(A)[0] < 1.0 - np.cos(np.radians(min_angle)):
        return None
    point = np.linalg.solve(A, normals.T @ at)
    return point if np.abs(normals @ point - at).max() <= off else None


def split_by_direction(graph: EdgeGraph, *, tolerance: float = 20.0,
                       min_length: float = 10.0) -> EdgeGraph:
    """Split every edge where its direction category changes.

    Parameters
    ----------
    graph : EdgeGraph
        E.g. a ground-truth graph whose hems run round a corner of a layer.
    tolerance : float
        Degrees, for the categories.
    min_length : float
        Pixels: shorter pieces keep the category of their neighbour (noise in a
        polyline is not a corner).

    Returns
    -------
    EdgeGraph
        The same junctions plus one (of degree 2) at every split; ``kind`` and ``side``
        are kept on the pieces; a junction lists the edges that end at it (a T-junction's
        passing edge is dropped from its list).

    Examples
    --------
    >>> from garment_perception.towel.graph import EdgeGraph, Junction, TowelEdge
    >>> bent = TowelEdge(0, np.array([[0.0, 0.0], [0.0, 80.0], [60.0, 85.0]]), (0, 1))
    >>> g = EdgeGraph((bent,), (Junction(0, bent.polyline[0], (0,)),
    ...                         Junction(1, bent.polyline[-1], (0,))))
    >>> [e.category() for e in split_by_direction(g).edges]
    ['vertical', 'horizontal']
    """
    pieces = []  # (polyline, (start, end), kind, side)
    junctions = {j.id: j.xy for j in graph.junctions}
    next_junction = max(junctions, default=-1) + 1
    for e in graph.edges:
        pts = e.polyline
        lengths = np.hypot(*np.diff(pts, axis=0).T)
        seg = [direction_category(pts[i], pts[i + 1], tolerance=tolerance)
               if lengths[i] > 0 else None for i in range(len(pts) - 1)]
        for i in range(len(seg)):  # short or empty segments take a neighbour's category
            if seg[i] is None or lengths[i] < min_length:
                seg[i] = next((seg[k] for k in range(i - 1, -1, -1) if seg[k] is not None),
                              seg[i])
        cuts = [i for i in range(1, len(seg)) if seg[i] is not None and seg[i] != seg[i - 1]]
        bounds = [0, *cuts, len(pts) - 1]
        start = e.junctions[0]
        for a, b in zip(bounds[:-1], bounds[1:], strict=True):
            if b == len(pts) - 1:
                end = e.junctions[1]
            else:
                end, next_junction = next_junction, next_junction + 1
                junctions[end] = pts[b]
            pieces.append((pts[a:b + 1], (start, end), e.kind, e.side))
            start = end
    edges = tuple(TowelEdge(k, p, ends, kind, side)
                  for k, (p, ends, kind, side) in enumerate(pieces))
    attached: dict = {jid: [] for jid in junctions}
    for e in edges:
        for j in e.junctions:
            attached[j].append(e.id)
    return EdgeGraph(edges, tuple(Junction(jid, np.asarray(xy), tuple(attached[jid]))
                                  for jid, xy in sorted(junctions.items())),
                     graph.grasp_pixel, graph.image_size)
