"""Decomposing a hanging towel into triangular and quadrangular layers (report 3.2.2).

The towel hangs from the grasp point. Edge ends near the grasp point are taken to start
at it, and a "vertical" edge (vertical or inclined, not horizontal) whose upper end is
free and that points towards the grasp point is extended to it: its upper part is hidden
behind the cloth. Then, from the lowest junction not examined yet upwards, the two edges
leaving it upwards lead to two junctions; if those are joined by an edge the layer is a
triangle, if both reach a common higher junction it is a quadrangle. A junction is the
lower junction of at most one layer and takes part in at most ``N - 1`` layers, ``N``
its number of edges.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from garment_perception.towel.graph import HORIZONTAL, EdgeGraph, Junction, TowelEdge

__all__ = ["Layer", "attach_to_grasp", "decompose_layers", "walk_side"]


@dataclass(frozen=True)
class Layer:
    """One layer of the hanging towel.

    Attributes
    ----------
    junctions : tuple of int
        Its corners, lowest first, then round the layer (3 for a triangle, 4 for a
        quadrangle, 5 or 6 when the search allows them).
    edges : tuple of int
        The edges round it from the lowest corner, in order (a side may be several
        edges).
    """

    junctions: tuple
    edges: tuple

    @property
    def kind(self) -> str:
        """``"triangle"``, ``"quadrangle"``, ``"pentagon"`` or ``"hexagon"``."""
        return {3: "triangle", 4: "quadrangle", 5: "pentagon"}.get(len(self.junctions),
                                                                 "hexagon")

    @property
    def lowest(self) -> int:
        """Its lowest corner (a junction id)."""
        return self.junctions[0]

    def polygon(self, graph: EdgeGraph) -> np.ndarray:
        """Its corners ``(x, y)`` in pixels, shape (3 or 4, 2)."""
        return np.array([graph.junction(j).xy for j in self.junctions])

    def to_dict(self) -> dict:
        """Return the layer as plain lists (JSON-ready)."""
        return {"kind": self.kind, "junctions": list(self.junctions),
                "edges": list(self.edges)}


def attach_to_grasp(graph: EdgeGraph, *, radius: float = 15.0,
                    tolerance: float = 20.0, aim: float = 25.0,
                    reach: float | None = None, free_ends: bool = True) -> EdgeGraph:
    """Make the edges that start near the grasp point, or point at it, start at it.

    Parameters
    ----------
    graph : EdgeGraph
        With :attr:`EdgeGraph.grasp_pixel` set.
    radius : float, default 15
        Pixels: junctions this close to the grasp point become the grasp junction.
    tolerance : float, default 20
        Degrees, for the direction categories.
    aim : float, default 25
        Degrees: a non-horizontal edge whose free upper end lies below the grasp point
        and whose direction points within this of it is extended to it (its upper part
        is hidden).
    reach : float, optional
        Pixels: only free ends this close to the grasp point are extended (default: any
        distance).
    free_ends : bool, default True
        Extend only edges whose upper end is free; False: also those whose upper end
        is a junction with other edges (each such edge gets its own straight piece).

    Returns
    -------
    EdgeGraph
        With one junction at the grasp point (the last one); edges extended by a
        straight piece.

    Raises
    ------
    ValueError
        If the graph has no grasp pixel.
    """
    if graph.grasp_pixel is None:
        raise ValueError("the graph has no grasp pixel: pass it to build the layers")
    grasp = np.asarray(graph.grasp_pixel, dtype=np.float64)
    gid = max((j.id for j in graph.junctions), default=-1) + 1
    near = {j.id for j in graph.junctions if np.hypot(*(j.xy - grasp)) <= radius}
    degree = {j.id: j.degree for j in graph.junctions}
    edges = []
    for e in graph.edges:
        pts, ends = e.polyline, list(e.junctions)
        for k in (0, 1):
            if ends[k] in near:
                ends[k] = gid
        upper = 0 if pts[0, 1] <= pts[-1, 1] else 1
        if gid not in ends and (degree.get(ends[upper], 0) <= 1 or not free_ends) \
                and e.category(tolerance) != HORIZONTAL:
            top, below = (pts[0], pts[1]) if upper == 0 else (pts[-1], pts[-2])
            to_grasp, along = grasp - top, top - below
            cos = (to_grasp @ along) / max(np.hypot(*to_grasp) * np.hypot(*along), 1e-12)
            near_enough = reach is None or np.hypot(*to_grasp) <= reach
            if top[1] > grasp[1] and cos >= np.cos(np.radians(aim)) and near_enough:
                pts = np.vstack([grasp, pts]) if upper == 0 else np.vstack([pts, grasp])
                ends[upper] = gid
        edges.append(TowelEdge(e.id, pts, tuple(ends), e.kind, e.side))
    attached: dict = {}
    for e in edges:
        for j in e.junctions:
            attached.setdefault(j, []).append(e.id)
    junctions = [Junction(j.id, j.xy, tuple(attached[j.id])) for j in graph.junctions
                 if j.id not in near and j.id in attached]
    junctions.append(Junction(gid, grasp, tuple(attached.get(gid, ()))))
    return EdgeGraph(tuple(edges), tuple(junctions), grasp, graph.image_size)


def _sides(graph: EdgeGraph, corner: float) -> dict:
    """Corner-to-corner sides: chains of edges through junctions where they barely turn.

    A junction with exactly two edges that meet at less than ``corner`` radians of turn
    is a point along one side (a curved hem cut where its direction category changed),
    not a corner of a layer. Returns ``{junction: {junction: (edge ids, ...)}}`` over
    the remaining (corner) junctions. Where several chains join the same two corners (a
    hem and a fold between the same points) only the first is kept: a known limit of
    this first version of the layer search.
    """
    ends: dict = {}
    for e in graph.edges:
        a, b = e.junctions
        if a != b:
            ends.setdefault(a, []).append(e)
            ends.setdefault(b, []).append(e)

    def heading(e, j):  # unit direction leaving junction j along edge e
        p = e.polyline if e.junctions[0] == j else e.polyline[::-1]
        d = p[min(1, len(p) - 1)] - p[0]
        return d / max(np.hypot(*d), 1e-12)

    def passes(j):
        es = ends.get(j, [])
        if len(es) != 2:
            return False
        u, v = heading(es[0], j), heading(es[1], j)
        return np.arccos(np.clip(-(u @ v), -1.0, 1.0)) < corner

    corners = [j.id for j in graph.junctions if not passes(j.id) and j.id in ends]
    links: dict = {j: {} for j in corners}
    for start in corners:
        for e in ends[start]:
            chain, j, edge = [e.id], start, e
            while True:
                j = edge.junctions[1] if edge.junctions[0] == j else edge.junctions[0]
                if not passes(j):
                    break
                edge = next(x for x in ends[j] if x.id != edge.id)
                chain.append(edge.id)
                if len(chain) > len(graph.edges):
                    break  # a closed loop of pass-through junctions
            if j in links and j != start:
                links[start].setdefault(j, tuple(chain))
    return links


def decompose_layers(graph: EdgeGraph, *, corner_angle: float = 35.0,
                     max_corners: int = 4) -> list[Layer]:
    """Find the towel's triangular and quadrangular layers, from the lowest corner up.

    Parameters
    ----------
    graph : EdgeGraph
        Edges of one direction category each
        (:func:`~garment_perception.towel.junctions.split_by_direction`), ideally
        attached to the grasp point (:func:`attach_to_grasp`).

    corner_angle : float, default 35
        Degrees: where two edges meet turning less than this, the junction is a point on
        a side, not a corner.
    max_corners : {4, 5, 6}, default 4
        Beyond the report: where no triangle or quadrangle closes at a corner, a convex
        polygon of up to this many corners may (a rectangle with one corner folded over
        leaves a pentagon; the path between the two upward sides runs through corners
        above the lowest one).

    Returns
    -------
    list of Layer
        In the order found (lowest corner first). Empty if no corner has two sides
        leading up to corners that close a triangle or a quadrangle (or, with
        ``max_corners``, a larger convex polygon).

    Raises
    ------
    ValueError
        If ``max_corners`` is not 4, 5 or 6.

    Notes
    -----
    O(J d^3) for J junctions of degree at most d; the larger polygons add O(J d^(m-1))
    for ``m = max_corners``.

    Examples
    --------
    A square hanging from its top corner, one fold across it: two triangles.

    >>> from garment_perception.towel.junctions import _graph_from_polylines
    >>> top, left, right, low = [50, 0], [0, 50], [100, 50], [50, 100]
    >>> sides = [[top, left], [top, right], [left, low], [right, low], [left, right]]
    >>> g = _graph_from_polylines([np.array(s, float) for s in sides], 2.0)
    >>> [layer.kind for layer in decompose_layers(g)]
    ['triangle', 'triangle']
    """
    if max_corners not in (4, 5, 6):
        raise ValueError(f"max_corners must be 4, 5 or 6, got {max_corners!r}")
    xy = {j.id: j.xy for j in graph.junctions}
    links = _sides(graph, np.radians(corner_angle))
    uses = {j: 0 for j in links}
    # a junction with N sides takes part in at most N - 1 layers
    capacity = {j: max(len(links[j]) - 1, 0) for j in links}
    layers: list[Layer] = []
    seen: set = set()
    for low in sorted(links, key=lambda j: -xy[j][1]):  # lowest first
        if uses[low] >= capacity[low]:
            continue
        # the edges leaving upwards (a level neighbour counts: a fold across the towel)
        up = sorted((n for n in links[low] if xy[n][1] <= xy[low][1]),
                    key=lambda n: xy[n][0])
        found = None
        for i in range(len(up)):
            for k in range(i + 1, len(up)):
                a, b = up[i], up[k]
                if uses[a] >= capacity[a] or uses[b] >= capacity[b]:
                    continue
                if b in links[a]:
                    found = Layer((low, a, b), links[low][a] + links[a][b] + links[b][low])
                else:
                    common = [c for c in links[a] if c in links[b] and c != low
                              and xy[c][1] < max(xy[a][1], xy[b][1])]
                    if common:
                        c = min(common, key=lambda c: xy[c][1])
                        found = Layer((low, a, c, b), links[low][a] + links[a][c]
                                      + links[c][b] + links[b][low])
                if found is not None and frozenset(found.edges) not in seen:
                    break
                found = None
            if found is not None:
                break
        if found is None and max_corners > 4:
            found = _convex_layer(low, up, links, xy, uses, capacity, seen, max_corners)
        if found is None:
            continue
        seen.add(frozenset(found.edges))
        layers.append(found)
        for j in found.junctions:
            uses[j] += 1
    return layers


def _convex_layer(low, up, links, xy, uses, capacity, seen, max_corners, *,
                  straight: float = 10.0, min_area: float = 50.0):
    """Return the smallest convex polygon of 5 to ``max_corners`` corners closing at ``low``.

    Its two sides at ``low`` lead up to ``a`` and ``b`` (from ``up``); the rest runs from
    ``a`` to ``b`` through corners above ``low`` with capacity left. A turn the wrong
    way by less than ``straight`` degrees still counts as convex (a side bent a little).
    """
    def turns_one_way(pts):
        d = np.roll(pts, -1, axis=0) - pts
        e = np.roll(d, -1, axis=0)
        sine = (d[:, 0] * e[:, 1] - d[:, 1] * e[:, 0]) / np.maximum(
            np.hypot(*d.T) * np.hypot(*e.T), 1e-12)
        limit = np.sin(np.radians(straight))
        return bool(np.all(sine >= -limit) or np.all(sine <= limit))

    best = None
    for i, a in enumerate(up):
        for b in up[i + 1:]:
            if uses[a] >= capacity[a] or uses[b] >= capacity[b]:
                continue
            stack = [(a,)]
            while stack:  # simple paths a -> b of 3 to max_corners - 2 sides
                path = stack.pop()
                for n in links[path[-1]]:
                    if n == b and len(path) >= 3:
                        corners = (low, *path, b)
                        pts = np.array([xy[c] for c in corners])
                        nxt = np.roll(pts, -1, axis=0)
                        area = 0.5 * abs((pts[:, 0] * nxt[:, 1] - pts[:, 1] * nxt[:, 0]).sum())
                        edges = sum((links[p][q] for p, q in zip(corners, (*corners[1:], low),
                                                                  strict=True)), ())
                        if area >= min_area and turns_one_way(pts) \
                                and frozenset(edges) not in seen \
                                and (best is None or len(corners) < len(best.junctions)):
                            best = Layer(corners, edges)
                    elif n not in (b, low, *path) and xy[n][1] <= xy[low][1] \
                            and uses[n] < capacity[n] and len(path) < max_corners - 2:
                        stack.append((*path, n))
    return best


def _heading(polyline: np.ndarray, xy: np.ndarray, reach: float) -> np.ndarray:
    """Return the unit direction of a polyline leaving its end ``xy``."""
    p = polyline if np.hypot(*(polyline[0] - xy)) <= np.hypot(*(polyline[-1] - xy)) \
        else polyline[::-1]
    run = np.cumsum(np.r_[0.0, np.hypot(*np.diff(p, axis=0).T)])
    k = min(int(np.searchsorted(run, min(reach, run[-1]))), len(p) - 1)
    d = p[k] - p[0]
    return d / max(np.hypot(*d), 1e-12)


def walk_side(graph: EdgeGraph, start: int, edge: int, *, corner_angle: float = 35.0,
              stop_xy=None, stop_radius: float = 15.0, reach: float = 20.0) -> tuple:
    """Follow a side of the towel from a junction until it turns or ends.

    At each junction the walk goes on along the edge that turns least; it stops where
    the least turn exceeds ``corner_angle`` (a corner), where no edge goes on (the hem
    ends), or within ``stop_radius`` of ``stop_xy`` (the grasp point).

    Parameters
    ----------
    graph : EdgeGraph
    start : int
        Junction id to leave from.
    edge : int
        Edge id to leave along.
    corner_angle : float, default 35
        Degrees.
    stop_xy : array_like of shape (2,), optional
    stop_radius : float, default 15
        Pixels.
    reach : float, default 20
        Pixels of an edge over which its direction is measured.

    Returns
    -------
    (int, str, tuple of int)
        The junction where it stopped, why (``"corner"``, ``"end"`` or ``"grasp"``) and
        the edges walked.

    Notes
    -----
    O(sum of the degrees of the junctions passed).
    """
    limit = np.radians(corner_angle)
    j, e = start, graph.edge(edge)
    walked = [edge]
    while True:
        nxt = e.junctions[1] if e.junctions[0] == j else e.junctions[0]
        here = graph.junction(nxt)
        if stop_xy is not None and np.hypot(*(here.xy - np.asarray(stop_xy))) < stop_radius:
            return nxt, "grasp", tuple(walked)
        travel = -_heading(e.polyline, here.xy, reach)
        options = [(np.arccos(np.clip(travel @ _heading(graph.edge(k).polyline, here.xy,
                                                        reach), -1.0, 1.0)), k)
                   for k in here.edges if k not in walked]
        if not options:
            return nxt, "end", tuple(walked)
        turn, k = min(options)
        if turn > limit:
            return nxt, "corner", tuple(walked)
        walked.append(k)
        j, e = nxt, graph.edge(k)
