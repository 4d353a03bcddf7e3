r"""The edge-and-junction graph of a hanging towel (report section 3.2).

The report's towel reasoning starts from the visible *edges* (the towel's hems and the
folds where the cloth turns away from the camera), each a straight-ish polyline of one
direction category, and the *junctions* where they meet. Its own evaluation gave this
graph by hand; :mod:`garment_perception.sim.edge_graph` writes it exactly for simulated
towels, and the depth front end will build it from a depth image. This module holds the
graph (a small immutable structure, apart from the algorithms on it), reads and writes
its JSON, and classifies edge directions.

Directions follow the report: **vertical**, **right-inclined** (the upper end to the
right of the lower one, "/"), **left-inclined** ("\\") and **horizontal**, each within a
tolerance; in the image, y down.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, replace
from functools import cached_property
from pathlib import Path

import numpy as np

from garment_perception.errors import DatasetError

__all__ = [
    "VERTICAL",
    "RIGHT",
    "LEFT",
    "HORIZONTAL",
    "GRAPH_FORMAT",
    "TowelEdge",
    "Junction",
    "EdgeGraph",
    "direction_category",
    "read_edge_graph",
]

VERTICAL, RIGHT, LEFT, HORIZONTAL = "vertical", "right", "left", "horizontal"
GRAPH_FORMAT = "garment-perception/towel-edge-graph/1"


def direction_category(p, q, *, tolerance: float = 20.0) -> str:
    """Classify the direction of the segment from ``p`` to ``q``.

    Parameters
    ----------
    p, q : array_like of shape (2,)
        End points ``(x, y)`` in pixels, y down (either order).
    tolerance : float, default 20
        Degrees: within this of vertical the segment is vertical, within this of
        horizontal it is horizontal; in between it inclines right or left.

    Returns
    -------
    {"vertical", "right", "left", "horizontal"}
        "right": the upper end lies to the right of the lower one.

    Raises
    ------
    ValueError
        If the two points coincide or the tolerance is not in [0, 45].

    Examples
    --------
    >>> direction_category([0, 0], [3, 100]), direction_category([0, 10], [10, 0])
    ('vertical', 'right')
    >>> direction_category([0, 0], [10, 10]), direction_category([0, 0], [100, -5])
    ('left', 'horizontal')
    """
    if not 0.0 <= tolerance <= 45.0:
        raise ValueError(f"tolerance must be in [0, 45] degrees, got {tolerance}")
    (x0, y0), (x1, y1) = np.asarray(p, dtype=np.float64), np.asarray(q, dtype=np.float64)
    if x0 == x1 and y0 == y1:
        raise ValueError("a direction needs two distinct points")
    if y1 > y0:  # measure from the lower end (larger y) to the upper one
        x0, y0, x1, y1 = x1, y1, x0, y0
    # angle from the upward vertical, positive towards the right: 0 vertical, 90 horizontal
    angle = np.degrees(np.arctan2(x1 - x0, y0 - y1))
    if abs(angle) <= tolerance:
        return VERTICAL
    if abs(angle) >= 90.0 - tolerance:
        return HORIZONTAL
    return RIGHT if angle > 0 else LEFT


@dataclass(frozen=True, eq=False)
class TowelEdge:
    """One visible edge: a hem of the towel or a fold.

    Attributes
    ----------
    id : int
    polyline : ndarray of shape (K, 2)
        ``(x, y)`` in pixels, ``K >= 2``.
    junctions : tuple of int
        The junctions at its start and end.
    kind : str or None
        ``"hem"`` or ``"fold"`` when known (ground truth), else None.
    side : str or None
        Ground truth: the towel side of a hem (``"u0"``, ``"u1"``, ``"v0"``, ``"v1"``).
    """

    id: int
    polyline: np.ndarray
    junctions: tuple
    kind: str | None = None
    side: str | None = None

    @property
    def length(self) -> float:
        """Length of the polyline in pixels."""
        return float(np.hypot(*np.diff(self.polyline, axis=0).T).sum())

    @property
    def ends(self) -> np.ndarray:
        """The first and last points, shape (2, 2)."""
        return self.polyline[[0, -1]]

    def category(self, tolerance: float = 20.0) -> str:
        """Classify the direction of the chord between its ends.

        A closed edge (its ends at one point) takes the chord from its first point to
        the point farthest from it.
        """
        a, b = self.polyline[0], self.polyline[-1]
        if a[0] == b[0] and a[1] == b[1]:
            b = self.polyline[np.argmax(np.hypot(*(self.polyline - a).T))]
            if a[0] == b[0] and a[1] == b[1]:
                return VERTICAL  # a single point: no direction to read, any will do
        return direction_category(a, b, tolerance=tolerance)

    def to_dict(self) -> dict:
        """Return the edge in the graph's JSON form."""
        return {"id": self.id, "kind": self.kind, "side": self.side,
                "polyline": np.round(self.polyline, 2).tolist(),
                "junctions": list(self.junctions), "length_px": round(self.length, 2)}


@dataclass(frozen=True, eq=False)
class Junction:
    """Where edges meet (or one ends).

    Attributes
    ----------
    id : int
    xy : ndarray of shape (2,)
        Pixels.
    edges : tuple of int
        The edges that meet here: that end here, or (a T-junction) pass through.
    """

    id: int
    xy: np.ndarray
    edges: tuple

    @property
    def degree(self) -> int:
        """Number of edge ends at the junction."""
        return len(self.edges)

    def to_dict(self) -> dict:
        """Return the junction in the graph's JSON form."""
        return {"id": self.id, "xy": np.round(self.xy, 2).tolist(), "edges": list(self.edges),
                "degree": self.degree}


@dataclass(frozen=True, eq=False)
class EdgeGraph:
    """Edges and junctions of one view of a hanging towel.

    Attributes
    ----------
    edges : tuple of TowelEdge
    junctions : tuple of Junction
    grasp_pixel : ndarray of shape (2,) or None
        Where the towel is held, pixels.
    image_size : tuple of int or None
        ``(width, height)``.
    """

    edges: tuple
    junctions: tuple
    grasp_pixel: np.ndarray | None = None
    image_size: tuple | None = None

    def edge(self, i: int) -> TowelEdge:
        """Return the edge with id ``i``."""
        return self._edges_by_id[i]

    def junction(self, i: int) -> Junction:
        """Return the junction with id ``i``."""
        return self._junctions_by_id[i]

    @cached_property
    def _edges_by_id(self) -> dict:
        return {e.id: e for e in self.edges}

    @cached_property
    def _junctions_by_id(self) -> dict:
        return {j.id: j for j in self.junctions}

    def scaled(self, factor: float) -> EdgeGraph:
        """Return the same graph with every pixel coordinate multiplied by ``factor``.

        Examples
        --------
        >>> e = TowelEdge(0, np.array([[0.0, 0.0], [10.0, 5.0]]), (0, 1))
        >>> g = EdgeGraph((e,), (Junction(0, e.polyline[0], (0,)),
        ...                      Junction(1, e.polyline[1], (0,))), np.array([0.0, 0.0]))
        >>> g.scaled(2).edges[0].polyline[-1].tolist(), g.scaled(2).junction(1).xy.tolist()
        ([20.0, 10.0], [20.0, 10.0])
        """
        f = float(factor)
        g = self.transformed([[f, 0.0, 0.0], [0.0, f, 0.0]])
        size = None if self.image_size is None else \
            (round(self.image_size[0] * f), round(self.image_size[1] * f))
        return EdgeGraph(g.edges, g.junctions, g.grasp_pixel, size)

    def transformed(self, affine) -> EdgeGraph:
        """Return the same graph with every pixel coordinate mapped by a 2 x 3 affine.

        ``[x', y'] = affine @ [x, y, 1]``; the image size is kept (for a turn about a
        point inside the image, say).

        Examples
        --------
        >>> e = TowelEdge(0, np.array([[0.0, 0.0], [10.0, 5.0]]), (0, 1))
        >>> g = EdgeGraph((e,), (Junction(0, e.polyline[0], (0,)),
        ...                      Junction(1, e.polyline[1], (0,))), np.array([0.0, 0.0]))
        >>> g.transformed([[0, -1, 0], [1, 0, 0]]).edges[0].polyline[-1].tolist()
        [-5.0, 10.0]
        """
        A = np.asarray(affine, dtype=np.float64)

        def mapped(xy):
            return np.asarray(xy, dtype=np.float64) @ A[:, :2].T + A[:, 2]

        edges = tuple(replace(e, polyline=mapped(e.polyline)) for e in self.edges)
        junctions = tuple(replace(j, xy=mapped(j.xy)) for j in self.junctions)
        return EdgeGraph(edges, junctions,
                         None if self.grasp_pixel is None else mapped(self.grasp_pixel),
                         self.image_size)

    def lowest_junction(self) -> Junction:
        """Return the junction lowest in the image (largest y).

        It is the towel's lowest point when the visible edges reach that far.
        """
        if not self.junctions:
            raise DatasetError("the graph has no junctions")
        return max(self.junctions, key=lambda j: j.xy[1])

    def to_dict(self) -> dict:
        """Return the graph in its JSON form (``GRAPH_FORMAT``)."""
        return {"format": GRAPH_FORMAT,
                "image_size": list(self.image_size) if self.image_size else None,
                "grasp_pixel": None if self.grasp_pixel is None
                else np.round(self.grasp_pixel, 2).tolist(),
                "edges": [e.to_dict() for e in self.edges],
                "junctions": [j.to_dict() for j in self.junctions]}

    @classmethod
    def from_dict(cls, data: dict) -> EdgeGraph:
        """Build a graph from its JSON form, checking that it holds together.

        Raises
        ------
        DatasetError
            If a field is missing or malformed, an edge has fewer than two points or
            names a junction that does not exist, or a junction lists an edge that does
            not exist.
        """
        if not isinstance(data, dict):
            raise DatasetError("an edge graph is a JSON object")
        fmt = data.get("format", GRAPH_FORMAT)
        if fmt != GRAPH_FORMAT:
            raise DatasetError(f"unknown edge-graph format {fmt!r} (expected {GRAPH_FORMAT})")
        try:
            edges = tuple(_edge(e) for e in data["edges"])
            junctions = tuple(Junction(int(j["id"]), _xy(j["xy"]),
                                       tuple(int(k) for k in j["edges"]))
                              for j in data["junctions"])
        except (KeyError, TypeError, ValueError) as exc:
            raise DatasetError(f"malformed edge graph: {exc!r}") from None
        grasp = data.get("grasp_pixel")
        size = data.get("image_size")
        graph = cls(edges, junctions, None if grasp is None else _xy(grasp),
                    None if size is None else (int(size[0]), int(size[1])))
        _check(graph)
        return graph


def _xy(value) -> np.ndarray:
    xy = np.asarray(value, dtype=np.float64).reshape(-1)
    if xy.shape != (2,) or not np.isfinite(xy).all():
        raise ValueError(f"not a finite point (x, y): {value!r}")
    return xy


def _edge(e: dict) -> TowelEdge:
    pts = np.asarray(e["polyline"], dtype=np.float64).reshape(-1, 2)
    if len(pts) < 2 or not np.isfinite(pts).all():
        raise ValueError(f"edge {e.get('id')}: a polyline needs two or more finite points")
    junctions = tuple(int(k) for k in e["junctions"])
    if len(junctions) != 2:
        raise ValueError(f"edge {e.get('id')}: needs a start and an end junction")
    return TowelEdge(int(e["id"]), pts, junctions, e.get("kind"), e.get("side"))


def _check(graph: EdgeGraph) -> None:
    edge_ids = [e.id for e in graph.edges]
    junction_ids = [j.id for j in graph.junctions]
    if len(set(edge_ids)) != len(edge_ids) or len(set(junction_ids)) != len(junction_ids):
        raise DatasetError("edge and junction ids must be unique")
    known = set(junction_ids)
    for e in graph.edges:
        missing = [j for j in e.junctions if j not in known]
        if missing:
            raise DatasetError(f"edge {e.id} ends at junction {missing[0]}, which the graph "
                               "does not have")
    by_id = graph._edges_by_id
    for j in graph.junctions:
        for k in j.edges:  # an edge may end here or pass through (a T-junction)
            if k not in by_id:
                raise DatasetError(f"junction {j.id} lists edge {k}, which the graph does "
                                   "not have")


def read_edge_graph(path) -> EdgeGraph:
    """Read an edge-and-junction graph from its JSON file.

    Parameters
    ----------
    path : str or path-like
        A file in the format of :mod:`garment_perception.sim.edge_graph` (the simulator
        writes one per towel; a hand-drawn graph in the same form works the same way).

    Returns
    -------
    EdgeGraph

    Raises
    ------
    DatasetError
        If the file is missing, not JSON, or not a consistent graph.
    """
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise DatasetError(f"{path}: no such edge-graph file") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise DatasetError(f"{path}: not a JSON edge graph ({exc})") from None
    try:
        return EdgeGraph.from_dict(data)
    except DatasetError as exc:
        raise DatasetError(f"{path}: {exc}") from None
