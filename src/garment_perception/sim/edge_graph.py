"""The ground-truth edge graph of a hanging towel: visible hems and folds with junctions.

The report evaluated its towel reasoning on edge-and-junction graphs drawn by hand; this
module draws them exactly from a simulated mesh. A towel shows two kinds of edge:

* **hems**: the towel's own border (mesh boundary edges), each on one side of the
  rectangle (``"u0"``, ``"u1"``, ``"v0"``, ``"v1"``: where ``u`` or ``v`` is 0 or 1);
* **folds**: where the cloth turns away from the camera (an interior mesh edge whose two
  triangles face opposite ways as seen from the camera: the contour generator).

Only the parts that the camera sees are kept. Chains of such mesh edges become polylines
in the image (Douglas-Peucker, OpenCV); their ends, merged when close, are the junctions.

JSON format (``"format": "garment-perception/towel-edge-graph/1"``)::

    {"format": ..., "image_size": [W, H], "grasp_pixel": [x, y] or null,
     "edges": [{"id", "kind": "hem" | "fold", "side": "u0" | ... | null,
                "polyline": [[x, y], ...], "junctions": [j_start, j_end],
                "length_px", "length_m"}],
     "junctions": [{"id", "xy": [x, y], "edges": [...], "degree"}]}
"""

from __future__ import annotations

import cv2
import numpy as np

__all__ = ["GRAPH_FORMAT", "feature_edges", "seen_on", "towel_edge_graph", "draw_edge_graph"]

GRAPH_FORMAT = "garment-perception/towel-edge-graph/1"
JOIN_PX = 6.0  # ends closer than this (pixels) meet in one junction
MIN_FOLD_M = 0.04  # shorter fold chains are wrinkles, not folds
MIN_EDGE_PX = 8.0


def feature_edges(vertices, triangles, uv, eye):
    """Hem and fold edges of a cloth mesh seen from a point.

    Parameters
    ----------
    vertices : ndarray of shape (V, 3)
        Positions.
    triangles : ndarray of shape (T, 3), int
        Counter-clockwise seen from the front.
    uv : ndarray of shape (V, 2)
        Pattern coordinates in [0, 1] (a rectangle's sides are where u or v is 0 or 1).
    eye : array_like of shape (3,)
        The camera centre, same frame as ``vertices``.

    Returns
    -------
    edges : ndarray of shape (E, 2), int64
        Vertex pairs.
    labels : list of str
        ``"hem:u0"`` ... ``"hem:v1"``, ``"hem:"`` (a border off the rectangle's sides) or
        ``"fold"``, one per edge.
    """
    tri = np.asarray(triangles, dtype=np.int64)
    v = np.asarray(vertices, dtype=np.float64)
    uniq, owners = _mesh_edges(tri)
    first, second = owners[:, 0], owners[:, 1]
    normal = np.cross(v[tri[:, 1]] - v[tri[:, 0]], v[tri[:, 2]] - v[tri[:, 0]])
    facing = np.sign(((np.asarray(eye) - v[tri].mean(axis=1)) * normal).sum(axis=1))
    two = second >= 0
    fold = two & (facing[first] != facing[np.maximum(second, 0)])
    hem = ~two
    edges, labels = [], []
    for i in np.flatnonzero(hem | fold):
        a, b = uniq[i]
        if hem[i]:
            side = ""
            for axis, name in ((0, "u"), (1, "v")):
                for value in (0.0, 1.0):
                    if abs(uv[a, axis] - value) < 1e-9 and abs(uv[b, axis] - value) < 1e-9:
                        side = f"{name}{int(value)}"
            labels.append(f"hem:{side}")
        else:
            labels.append("fold")
        edges.append((a, b))
    return np.array(edges, dtype=np.int64).reshape(-1, 2), labels


def seen_on(camera, rendering, points, own, *, radius: int = 1) -> np.ndarray:
    """Whether the camera sees each point on one of the triangles it lies on.

    A point of the mesh is in view when a pixel within ``radius`` pixels of its projection
    shows one of its own triangles (a vertex at a corner is the tip of its triangles,
    which may cover no pixel centre nearer than a pixel or two). Depth alone cannot
    tell: where the cloth turns away from the camera (a fold on the silhouette, a hem
    seen edge-on) the camera sees it at a grazing angle, and the pixel next to it shows
    the same cloth centimetres nearer.

    Parameters
    ----------
    camera : Camera
    rendering : Rendering
        Of the same mesh (its ``triangle`` map).
    points : array_like of shape (N, 3)
        World coordinates.
    own : array_like of shape (N, k), int
        The triangles each point lies on, padded with -1.
    radius : int
        Pixels.

    Returns
    -------
    ndarray of shape (N,), bool

    Notes
    -----
    O(N k radius^2).
    """
    pix, z = camera.project(np.asarray(points, dtype=np.float64))
    xi = np.rint(pix[:, 0]).astype(int)
    yi = np.rint(pix[:, 1]).astype(int)
    h, w = rendering.triangle.shape
    ok = (xi >= 0) & (xi < w) & (yi >= 0) & (yi < h) & (z > 0)
    r = int(radius)
    padded = np.pad(rendering.triangle, r, constant_values=-1)
    offsets = range(2 * r + 1)
    window = np.stack([padded[np.clip(yi + dy, 0, h + 2 * r - 1),
                              np.clip(xi + dx, 0, w + 2 * r - 1)]
                       for dy in offsets for dx in offsets], axis=1)
    own = np.asarray(own, dtype=np.int64).reshape(len(window), -1)
    hit = (window[:, :, None] == own[:, None, :]) & (own[:, None, :] >= 0)
    return ok & hit.any(axis=(1, 2))


def _mesh_edges(tri: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return a mesh's edges (sorted vertex pairs, lexicographic) and their triangles.

    ``owners`` has shape (E, 2): the one or two triangles on each edge, -1 padded.
    O(T log T) for T triangles.
    """
    half = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
    owner = np.tile(np.arange(len(tri)), 3)
    uniq, inverse, counts = np.unique(np.sort(half, axis=1), axis=0, return_inverse=True,
                                      return_counts=True)
    order = np.argsort(inverse.ravel(), kind="stable")
    starts = np.searchsorted(inverse.ravel()[order], np.arange(len(uniq)))
    owners = np.full((len(uniq), 2), -1, dtype=np.int64)
    owners[:, 0] = owner[order[starts]]
    two = counts == 2
    owners[two, 1] = owner[order[starts[two] + 1]]
    return uniq, owners


def _edge_triangles(edges: np.ndarray, triangles) -> np.ndarray:
    """Return the (one or two) triangles of each mesh edge, shape (E, 2), -1 padded."""
    uniq, owners = _mesh_edges(np.asarray(triangles, dtype=np.int64))
    key = np.sort(np.asarray(edges, dtype=np.int64).reshape(-1, 2), axis=1)
    width = int(uniq.max(initial=0)) + 1  # one integer per vertex pair, in uniq's order
    at = np.searchsorted(uniq[:, 0] * width + uniq[:, 1], key[:, 0] * width + key[:, 1])
    return owners[at]


def _chains(edges, labels):
    """Split the labelled edge graph into maximal chains of one label."""
    incident: dict[int, list[int]] = {}
    for k, (a, b) in enumerate(edges):
        incident.setdefault(int(a), []).append(k)
        incident.setdefault(int(b), []).append(k)

    def is_break(vertex):
        ks = incident[vertex]
        return len(ks) != 2 or labels[ks[0]] != labels[ks[1]]

    used = np.zeros(len(edges), dtype=bool)
    chains = []
    starts = [v for v in incident if is_break(v)] + list(incident)
    for start in starts:
        for k in incident[start]:
            if used[k]:
                continue
            path, vertex, edge = [start], start, k
            while True:
                used[edge] = True
                a, b = edges[edge]
                vertex = int(b) if int(a) == vertex else int(a)
                path.append(vertex)
                if vertex == start or is_break(vertex):
                    break
                nxt = [e for e in incident[vertex] if not used[e]]
                if not nxt:
                    break
                edge = nxt[0]
            chains.append((labels[k], path))
    return chains


def _point_segment_distance(p, a, b):
    ab = b - a
    t = np.clip(((p - a) @ ab) / max(ab @ ab, 1e-12), 0.0, 1.0)
    return float(np.linalg.norm(a + t * ab - p))


def towel_edge_graph(scene, rendering, grippers=None) -> dict:
    """Trace the visible hems and folds of a hanging towel as polylines with junctions.

    Parameters
    ----------
    scene : Scene
        A towel scene (rectangle pattern).
    rendering : Rendering
        The scene rendered from its camera (for visibility).
    grippers : dict, optional
        Gripper table with ``"pixel"`` entries (the grasp is recorded in the graph).

    Returns
    -------
    dict
        The graph in the JSON format of this module's docstring.
    """
    cam = scene.camera
    world_from_camera = np.linalg.inv(cam.camera_from_world)
    eye = world_from_camera[:3, 3]
    v = np.asarray(scene.vertices, dtype=np.float64)
    edges, labels = feature_edges(v, scene.triangles, scene.uv, eye)
    if len(edges):
        a, b = v[edges[:, 0]], v[edges[:, 1]]
        own = _edge_triangles(edges, scene.triangles)
        votes = sum(seen_on(cam, rendering, a + t * (b - a), own).astype(int)
                    for t in (0.25, 0.5, 0.75))
        keep = votes >= 2
        edges = edges[keep]
        labels = [lab for lab, k in zip(labels, keep, strict=True) if k]
    polylines = []
    for label, path in _chains(edges, labels):
        pts3 = v[path]
        length_m = float(np.linalg.norm(np.diff(pts3, axis=0), axis=1).sum())
        if label == "fold" and length_m < MIN_FOLD_M:
            continue
        pix, _ = cam.project(pts3)
        closed = path[0] == path[-1]
        simple = cv2.approxPolyDP(pix.astype(np.float32).reshape(-1, 1, 2), 1.5, closed)
        simple = simple.reshape(-1, 2).astype(np.float64)
        if closed:
            simple = np.vstack([simple, simple[:1]])
        length_px = float(np.linalg.norm(np.diff(pix, axis=0), axis=1).sum())
        if length_px < MIN_EDGE_PX:
            continue
        kind, _, side = label.partition(":")
        polylines.append({"kind": kind, "side": side or None, "polyline": simple,
                          "length_px": length_px, "length_m": length_m})
    # junctions: the ends, merged when close; an end on another edge's interior joins it
    ends = [(i, j, p["polyline"][0 if j == 0 else -1]) for i, p in enumerate(polylines)
            for j in (0, 1)]
    junctions: list[dict] = []
    for i, j, xy in ends:
        for junction in junctions:
            if np.linalg.norm(junction["xy"] - xy) < JOIN_PX:
                junction["members"].append((i, j))
                break
        else:
            junctions.append({"xy": xy.copy(), "members": [(i, j)]})
    for junction in junctions:
        junction["xy"] = np.mean([polylines[i]["polyline"][0 if j == 0 else -1]
                                  for i, j in junction["members"]], axis=0)
        touching = {i for i, _ in junction["members"]}
        for k, p in enumerate(polylines):
            if k in touching:
                continue
            line = p["polyline"]
            d = min(_point_segment_distance(junction["xy"], line[s], line[s + 1])
                    for s in range(len(line) - 1))
            if d < JOIN_PX:
                touching.add(k)
        junction["edges"] = sorted(touching)
    out_edges = []
    for i, p in enumerate(polylines):
        ends_of = [next(n for n, jn in enumerate(junctions) if (i, j) in jn["members"])
                   for j in (0, 1)]
        out_edges.append({"id": i, "kind": p["kind"], "side": p["side"],
                          "polyline": np.round(p["polyline"], 2).tolist(),
                          "junctions": ends_of, "length_px": round(p["length_px"], 2),
                          "length_m": round(p["length_m"], 4)})
    grasp = None
    if grippers:
        grasp = next(iter(grippers.values()))["pixel"]
    return {
        "format": GRAPH_FORMAT, "image_size": [cam.width, cam.height], "grasp_pixel": grasp,
        "edges": out_edges,
        "junctions": [{"id": n, "xy": np.round(jn["xy"], 2).tolist(), "edges": jn["edges"],
                       "degree": len(jn["edges"])} for n, jn in enumerate(junctions)],
    }


def draw_edge_graph(image, graph) -> np.ndarray:
    """Draw a towel edge graph onto an RGB image in place (hems yellow, folds cyan).

    Parameters
    ----------
    image : ndarray of shape (H, W, 3), uint8
        Drawn on.
    graph : dict
        As returned by :func:`towel_edge_graph`.

    Returns
    -------
    ndarray
        ``image``.
    """
    for edge in graph["edges"]:
        colour = (255, 230, 0) if edge["kind"] == "hem" else (0, 230, 255)
        pts = np.round(np.asarray(edge["polyline"]) * 4).astype(np.int32).reshape(-1, 1, 2)
        cv2.polylines(image, [pts], False, colour, 2, cv2.LINE_AA, shift=2)
    for junction in graph["junctions"]:
        x, y = junction["xy"]
        cv2.circle(image, (int(round(x)), int(round(y))), 4, (255, 40, 40), -1)
    return image
