"""Towels hanging from a corner as flat layers: the report's configurations, by exact geometry.

The report (section 3) reasons about a towel that, held by one corner, "will exhibit
simple folds, largely resembling layers of planar polygons", and it evaluated that
reasoning on 50 such configurations whose edges and junctions were drawn by hand. The
physically simulated towels (:mod:`garment_perception.sim.scenarios`) are far messier
than that (a median of 6 folds, a side in up to 7 pieces). This module makes the
report's kind of configuration exactly, with no physics engine:

1. a rectangle (a flat towel) hangs from one corner ``G``: it turns about ``G`` until
   its centre of mass lies straight below it;
2. it is folded up to three times along a line through ``G`` (the report: folds
   "usually start close to the grasping point"), sometimes once along a line lower
   down; each fold reflects the layers on one side of the line across it, laid in
   front of the rest or behind it, and the folded stack hangs again from ``G``;
3. configurations that break the report's premises are drawn again: the lowest point
   must be the corner ``L`` opposite ``G``, and the layer holding it must cover the
   towel's diagonal (no lower fold moved ``L``: it is still a diagonal's length from
   ``G``).

The visible edges, front layer first, are the layers' borders not covered by a layer in
front: a hem where the border is the towel's own side (``"u0"``, ``"u1"``, ``"v0"``,
``"v1"``, as in :mod:`garment_perception.sim.edge_graph`), a fold where it is a fold
line. Noded where they meet, they make the ground-truth edge graph, in the simulator's
JSON format.

A depth image can be rendered too (:func:`render_layered_towel`): each layer a plane
facing the camera, a fixed gap behind the layer in front of it. That gap is this
model's one free physical parameter: a real towel's layers hang touching, and it is the
bulge of the cloth at a fold and the air between loose layers that part them in depth.
The front end sees a border only where the depth jumps by
:attr:`~garment_perception.towel.edges.EdgeParameters.jump` or more, so the benchmark
is read against the gap it was rendered with.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import shapely
from shapely import affinity

from garment_perception.sim.camera import XTION_K, structured_light_noise
from garment_perception.sim.render import Rendering, depth_to_millimetres, render
from garment_perception.towel.graph import EdgeGraph, Junction, TowelEdge

__all__ = ["LayeredTowel", "layered_towel", "render_layered_towel", "write_layered_towels"]

_EPS = 1e-6  # metres: points this close are one point
_PX_PER_M = 400.0  # a towel about 1.4 m from a VGA depth camera (f = 570 px)
_GRASP_PX = np.array([320.0, 40.0])
_GRID_PX = 0.01  # the graph's coordinates are rounded to this


@dataclass(frozen=True)
class LayeredTowel:
    """One towel hanging from a corner as flat layers.

    Attributes
    ----------
    graph : EdgeGraph
        The visible hems and folds (``kind`` and ``side`` set), in pixels of a 640 x 480
        image, the grasp pixel set.
    width, height : float
        Metres along the towel's ``u`` and ``v`` directions.
    held : tuple of float
        ``(u, v)`` of the held corner, each 0 or 1.
    folds : int
        How many folds it has.
    layers : int
        How many layers the folded towel has (pieces of cloth, front to back).
    pieces : tuple of dict
        The layers, front to back: ``"flat_m"`` (the piece's corners on the flat towel,
        metres, ``(u * width, v * height)``), ``"to_px"`` (the 2 x 3 affine map from
        there to the image) and ``"polygon_px"`` (its corners in the image).
    px_per_m : float
        The image scale of the front layer: a camera of focal length ``f`` pixels sees
        it ``f / px_per_m`` metres away (:func:`render_layered_towel`).
    """

    graph: EdgeGraph
    width: float
    height: float
    held: tuple
    folds: int
    layers: int
    pieces: tuple = ()
    px_per_m: float = _PX_PER_M

    def meta(self) -> dict:
        """Return the sample's description, in the simulator's ``meta.json`` keys."""
        return {"scenario": "towel-layered", "garment": "towel",
                "params": {"width": self.width, "height": self.height,
                           "folds": self.folds, "layers": self.layers,
                           "px_per_m": self.px_per_m},
                "steps": [{"action": "grasp", "uv": list(self.held)}],
                "pieces": list(self.pieces)}

    def at_distance(self, distance: float, *, focal: float = XTION_K[0, 0]) -> LayeredTowel:
        """Return the same towel seen from ``distance`` metres by a camera of ``focal`` px.

        The camera moves along its line of sight to the grasp point, so the image is
        scaled about the grasp pixel, which stays where it is: by ``focal / distance``
        over :attr:`px_per_m`. A towel brought closer may run out of the image; the
        graph keeps the points outside it, as the simulator's graphs do.

        Raises
        ------
        ValueError
            If ``distance`` or ``focal`` is not positive.

        Examples
        --------
        >>> towel = layered_towel(np.random.default_rng(0), folds=0)
        >>> far = towel.at_distance(2 * 570.3 / 400)
        >>> far.px_per_m, bool(np.allclose(far.graph.grasp_pixel, towel.graph.grasp_pixel))
        (200.0, True)
        """
        if not (distance > 0 and focal > 0):
            raise ValueError(f"distance and focal must be positive, got {distance!r} m "
                             f"and {focal!r} px")
        px_per_m = float(focal) / float(distance)
        s = px_per_m / self.px_per_m
        g = np.asarray(self.graph.grasp_pixel, dtype=np.float64)
        A = np.array([[s, 0.0, (1 - s) * g[0]], [0.0, s, (1 - s) * g[1]]])
        pieces = tuple({**p, "to_px": np.round(A @ np.vstack([p["to_px"], [0, 0, 1]]),
                                               9).tolist(),
                        "polygon_px": np.round(np.asarray(p["polygon_px"]) @ A[:, :2].T
                                               + A[:, 2], 3).tolist()}
                       for p in self.pieces)
        return replace(self, graph=self.graph.transformed(A), pieces=pieces,
                       px_per_m=px_per_m)


def layered_towel(rng: np.random.Generator, *, folds: int | None = None,
                  max_tries: int = 100) -> LayeredTowel:
    """Draw one towel hanging from a corner as flat layers.

    Parameters
    ----------
    rng : numpy.random.Generator
    folds : int, optional
        How many folds (default: 0 to 3 drawn, 1 and 2 most often). All but a lower
        fold pass through the grasp point.
    max_tries : int, default 100
        Draws before giving up (a towel is drawn again when ten fold lines in a row
        miss the stack, or when the folded towel breaks the report's premises: see
        the module's notes).

    Returns
    -------
    LayeredTowel

    Raises
    ------
    ValueError
        If ``folds`` is negative.
    RuntimeError
        If no draw in ``max_tries`` gives a towel that keeps the premises.

    Notes
    -----
    Polygon clipping and noding with shapely (GEOS): O(F L log L) for F folds and L
    layer borders.

    Examples
    --------
    >>> towel = layered_towel(np.random.default_rng(0), folds=0)
    >>> sorted(e.side for e in towel.graph.edges)  # a flat towel shows its four sides
    ['u0', 'u1', 'v0', 'v1']
    >>> layered_towel(np.random.default_rng(0), folds=-1)
    Traceback (most recent call last):
    ...
    ValueError: folds must be a count of folds (0 or more), got -1
    """
    if folds is not None and (int(folds) != folds or folds < 0):
        raise ValueError(f"folds must be a count of folds (0 or more), got {folds!r}")
    for _ in range(max_tries):
        long_side = rng.uniform(0.40, 0.65)
        short_side = long_side / rng.uniform(1.0, 2.0)
        width, height = (long_side, short_side) if rng.random() < 0.5 \
            else (short_side, long_side)
        held = (float(rng.integers(2)), float(rng.integers(2)))
        grasp = np.array([held[0] * width, held[1] * height])
        rect = shapely.box(0.0, 0.0, width, height)
        layers = _hang([(rect, np.eye(3))], grasp)
        n = int(rng.choice([0, 1, 2, 3], p=[0.1, 0.4, 0.35, 0.15])) if folds is None \
            else folds
        lower = n > 0 and rng.random() < 0.3  # the last fold lower down, not through G
        for k in range(n):
            for _ in range(10):  # a line that cuts the stack in two
                folded = _random_fold(layers, grasp, rng, lower=lower and k == n - 1)
                if folded is not None:
                    layers = _hang(folded, grasp)
                    break
            else:
                break
        else:
            if not _hangs_as_assumed(layers, held, width, height):
                continue
            graph = _edge_graph(_visible_borders(layers, width, height), grasp)
            return LayeredTowel(graph, width, height, held, n, len(layers),
                                _pieces(layers, grasp))
    raise RuntimeError(f"no layered towel hung from its corner in {max_tries} draws")


def render_layered_towel(towel: LayeredTowel, *, gap: float = 0.02, K=XTION_K,
                         width: int = 640, height: int = 480) -> tuple[Rendering, dict]:
    """Render a layered towel's depth image and find its corners in it.

    The front layer lies at the depth where the graph's scale holds
    (``K[0, 0] / towel.px_per_m``: 400 px per metre, about 1.43 m for an Xtion, unless
    moved by :meth:`LayeredTowel.at_distance`), each layer behind it ``gap`` further
    back, each a plane facing the camera whose image is the layer's polygon (so its
    borders fall on the graph's edges to the pixel). Nothing else is in view: pixels
    off the towel have no return.

    Parameters
    ----------
    towel : LayeredTowel
        With its ``pieces`` (as :func:`layered_towel` draws it).
    gap : float, default 0.02
        Metres between one layer and the next (see the module's notes).
    K : array_like of shape (3, 3), default XTION_K
        Camera intrinsics.
    width, height : int
        Image size in pixels.

    Returns
    -------
    rendering : Rendering
        Depth (metres, NaN off the towel) and per-pixel ground truth.
    landmarks : dict of str to dict
        ``corner_u0v0`` ... ``corner_u1v1``, each ``{"uv", "xyz", "pixel", "in_image",
        "visible"}`` in the simulator's ``meta.json`` form (camera frame = world frame):
        a corner is visible when a pixel within two of it shows its own layer.

    Raises
    ------
    ValueError
        If ``gap`` is not positive or the towel has no pieces.

    Notes
    -----
    Each convex layer is cut into a triangle fan and ray cast with
    :func:`~garment_perception.sim.render.render`: O(L + P) for L layer corners and P
    covered pixels.

    Examples
    --------
    >>> towel = layered_towel(np.random.default_rng(0), folds=1)
    >>> rendering, corners = render_layered_towel(towel, gap=0.02)
    >>> bool(np.isfinite(rendering.depth).any()), len(corners)
    (True, 4)
    """
    if not gap > 0:
        raise ValueError(f"gap must be positive metres, got {gap!r}")
    if not towel.pieces:
        raise ValueError("the towel has no pieces to render")
    k = np.asarray(K, dtype=np.float64)
    fx, fy, cx, cy = k[0, 0], k[1, 1], k[0, 2], k[1, 2]
    z0 = fx / towel.px_per_m
    vertices, triangles, layer_of = [], [], []
    for i, piece in enumerate(towel.pieces):
        px = np.asarray(piece["polygon_px"], dtype=np.float64)
        z = z0 + i * gap
        base = sum(len(v) for v in vertices)
        vertices.append(np.column_stack([(px[:, 0] - cx) * z / fx, (px[:, 1] - cy) * z / fy,
                                         np.full(len(px), z)]))
        fan = [(base, base + j, base + j + 1) for j in range(1, len(px) - 1)]
        triangles += fan
        layer_of += [i] * len(fan)
    rendering = render(np.vstack(vertices), np.array(triangles), k, width=width,
                       height=height)
    shown = np.where(rendering.triangle >= 0,
                     np.asarray(layer_of)[np.maximum(rendering.triangle, 0)], -1)
    landmarks = {}
    for u in (0.0, 1.0):
        for v in (0.0, 1.0):
            landmarks[f"corner_u{int(u)}v{int(v)}"] = _corner(
                towel, np.array([u * towel.width, v * towel.height]), shown, k, z0, gap) \
                | {"uv": [u, v]}
    return rendering, landmarks


def _corner(towel, flat, shown, K, z0: float, gap: float) -> dict:
    """Return a towel corner's pixel, camera point and visibility (front-most layer's)."""
    i = next((k for k, piece in enumerate(towel.pieces)
              if np.min(np.hypot(*(np.asarray(piece["flat_m"]) - flat).T)) < 1e-6), None)
    if i is None:  # cannot happen: the layers tile the towel
        raise ValueError(f"no layer holds the corner at {flat.tolist()} m")
    piece = towel.pieces[i]
    x, y = np.asarray(piece["to_px"]) @ np.append(flat, 1.0)
    z = z0 + i * gap
    h, w = shown.shape
    xi, yi = int(round(x)), int(round(y))
    inside = 0 <= xi < w and 0 <= yi < h
    near = shown[max(yi - 2, 0):yi + 3, max(xi - 2, 0):xi + 3]
    return {"xyz": [(x - K[0, 2]) * z / K[0, 0], (y - K[1, 2]) * z / K[1, 1], z],
            "pixel": [float(x), float(y)], "in_image": inside,
            "visible": bool(inside and (near == i).any())}


def write_layered_towels(folder, n: int, *, seed: int = 0,
                         layer_gap: float | None = None,
                         distance: float | None = None) -> list:
    """Write ``n`` layered towels, ``0000/`` ... , each ``edge_graph.json`` and ``meta.json``.

    Sample ``i`` is drawn from ``numpy.random.default_rng([seed, i])``, so a sample does
    not depend on how many are written. The folders read as a towel dataset:
    ``garment bench towel --data FOLDER --from-graph`` scores them. With ``layer_gap``,
    each sample also gets ``depth_mm.png``, ``depth_noisy_mm.png`` (through
    :func:`~garment_perception.sim.camera.structured_light_noise`, seeded
    ``[seed, i, 1]``), ``mask.png`` (:func:`render_layered_towel`) and ``viz.png`` (the
    depth with the true edges and corners, beside the noisy depth), and ``meta.json``
    the camera and the corners, so the whole chain can be scored from depth; the towels
    are the same as without it. With ``distance`` (metres), each towel is seen from
    that far (:meth:`LayeredTowel.at_distance`; by default about 1.43 m, 400 px per
    metre): the same towels, larger or smaller in the image.

    Returns
    -------
    list of dict
        Each sample's ``meta.json``.

    Raises
    ------
    ValueError
        If ``n`` is negative, or ``layer_gap`` or ``distance`` is not positive.
    """
    if n < 0:
        raise ValueError(f"n must be 0 or more, got {n}")
    if layer_gap is not None and not layer_gap > 0:
        raise ValueError(f"layer_gap must be positive metres, got {layer_gap!r}")
    if distance is not None and not distance > 0:
        raise ValueError(f"distance must be positive metres, got {distance!r}")
    out = Path(folder)
    rows = []
    for i in range(n):
        towel = layered_towel(np.random.default_rng([seed, i]))
        if distance is not None:
            towel = towel.at_distance(distance)
        sample = out / f"{i:04d}"
        sample.mkdir(parents=True, exist_ok=True)
        (sample / "edge_graph.json").write_text(json.dumps(towel.graph.to_dict()),
                                                encoding="utf-8")
        meta = {**towel.meta(), "seed": [seed, i]}
        if layer_gap is not None:
            meta = _write_depth(towel, sample, meta, layer_gap,
                                np.random.default_rng([seed, i, 1]))
        (sample / "meta.json").write_text(json.dumps(meta, indent=1), encoding="utf-8")
        rows.append(meta)
    return rows


# --- helpers -----------------------------------------------------------------------

def _write_depth(towel: LayeredTowel, sample: Path, meta: dict, gap: float,
                 rng: np.random.Generator) -> dict:
    """Write a towel's depth images and mask; return its meta with camera and corners."""
    import cv2

    rendering, landmarks = render_layered_towel(towel, gap=gap)
    h, w = rendering.depth.shape
    noisy = structured_light_noise(rendering.depth, XTION_K, rng=rng)
    cv2.imwrite(str(sample / "depth_mm.png"), depth_to_millimetres(rendering.depth))
    cv2.imwrite(str(sample / "depth_noisy_mm.png"), depth_to_millimetres(noisy))
    cv2.imwrite(str(sample / "mask.png"), rendering.mask.astype(np.uint8) * 255)
    cv2.imwrite(str(sample / "viz.png"), _viz(rendering.depth, noisy, towel.graph,
                                              landmarks)[..., ::-1])
    camera = {"K": XTION_K.tolist(), "camera_from_world": np.eye(4).tolist(),
              "width": w, "height": h}
    return {**meta, "params": {**meta["params"], "layer_gap": gap}, "camera": camera,
            "landmarks": landmarks}


def _viz(depth: np.ndarray, noisy: np.ndarray, graph: EdgeGraph, landmarks: dict):
    """Draw the exact depth with the true edges and corners beside the noisy depth (RGB)."""
    import cv2

    from garment_perception.sim.edge_graph import draw_edge_graph
    from garment_perception.sim.sample import _colour_depth

    left = draw_edge_graph(_colour_depth(depth), graph.to_dict())
    for mark in landmarks.values():  # white: in view; magenta: under a flap
        colour = (255, 255, 255) if mark["visible"] else (255, 0, 255)
        cv2.circle(left, tuple(int(round(c)) for c in mark["pixel"]), 6, colour, 2)
    right = _colour_depth(noisy)
    for image, text in ((left, "depth, true edges and corners"), (right, "noisy depth")):
        cv2.putText(image, text, (8, 20), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (255, 255, 255), 1)
    return np.hstack([left, right])


def _hang(layers: list, grasp: np.ndarray) -> list:
    """Turn the stack about the grasp point until its centre of mass is below it."""
    areas = np.array([p.area for p, _ in layers])
    centres = np.array([p.centroid.coords[0] for p, _ in layers])
    c = (areas[:, None] * centres).sum(axis=0) / areas.sum() - grasp
    # image axes (y down): straight below is +y
    turn = np.degrees(np.arctan2(c[0], c[1]))
    R = _rotation(turn, grasp)
    return [(affinity.affine_transform(p, _params(R)), R @ A) for p, A in layers]


def _rotation(degrees: float, about: np.ndarray) -> np.ndarray:
    """Return the 3 x 3 rotation by ``degrees`` about a point (image axes, y down)."""
    t = np.radians(degrees)
    c, s = np.cos(t), np.sin(t)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    T = np.eye(3)
    T[:2, 2] = about - R[:2, :2] @ about
    return T @ R


def _reflection(point: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """Return the 3 x 3 reflection across the line through ``point`` along ``direction``."""
    d = direction / np.hypot(*direction)
    M = 2 * np.outer(d, d) - np.eye(2)
    A = np.eye(3)
    A[:2, :2] = M
    A[:2, 2] = point - M @ point
    return A


def _params(A: np.ndarray) -> list:
    """Return shapely's affine parameters ``[a, b, d, e, xoff, yoff]`` of a 3 x 3 matrix."""
    return [A[0, 0], A[0, 1], A[1, 0], A[1, 1], A[0, 2], A[1, 2]]


def _fold(layers: list, point: np.ndarray, direction: np.ndarray, *, lift_left: bool,
          to_front: bool) -> list | None:
    """Fold every layer along a line; None if the line does not cut the stack in two."""
    d = direction / np.hypot(*direction)
    far = 10.0  # metres: the half-planes reach past any towel
    n = np.array([-d[1], d[0]])
    line = [point - far * d, point + far * d]
    left = shapely.Polygon([*line, line[1] + far * n, line[0] + far * n])
    right = shapely.Polygon([*line, line[1] - far * n, line[0] - far * n])
    lift, keep = (left, right) if lift_left else (right, left)
    R = _reflection(point, d)
    flaps, bases = [], []
    for poly, A in layers:
        for part, out in ((shapely.intersection(poly, lift), flaps),
                          (shapely.intersection(poly, keep), bases)):
            for piece in shapely.get_parts(part):
                if isinstance(piece, shapely.Polygon) and piece.area > 1e-4:
                    out.append((piece, A))
    if not flaps or not bases:
        return None
    lifted = [(affinity.affine_transform(p, _params(R)), R @ A) for p, A in flaps]
    # turning the flap over reverses its layers' order
    return lifted[::-1] + bases if to_front else bases + lifted[::-1]


def _towel_side(a, b, A_inv, width: float, height: float) -> str | None:
    """Return the towel side (``"u0"`` ... ``"v1"``) a layer border lies on, or None."""
    p, q = (A_inv[:2, :2] @ x + A_inv[:2, 2] for x in (a, b))
    for name, axis, value in (("u0", 0, 0.0), ("u1", 0, width), ("v0", 1, 0.0),
                              ("v1", 1, height)):
        if abs(p[axis] - value) < _EPS and abs(q[axis] - value) < _EPS:
            return name
    return None


def _visible_borders(layers: list, width: float, height: float) -> list:
    """``(LineString, side or None)`` of each visible stretch of a layer border."""
    covered = shapely.Polygon()
    out = []
    for poly, A in layers:
        A_inv = np.linalg.inv(A)
        hidden = covered.buffer(1e-8)  # a border along a front one was drawn with it
        for ring in (poly.exterior, *poly.interiors):
            xy = np.asarray(ring.coords)
            for a, b in zip(xy[:-1], xy[1:], strict=True):
                if np.hypot(*(b - a)) < _EPS:
                    continue
                seen = shapely.difference(shapely.LineString([a, b]), hidden)
                side = _towel_side(a, b, A_inv, width, height)
                out += [(s, side) for s in shapely.get_parts(seen)
                        if isinstance(s, shapely.LineString) and s.length > 1e-4]
        covered = shapely.union(covered, poly)
    return out


def _pieces(layers: list, grasp_m: np.ndarray) -> tuple:
    """Each layer's flat corners, its map to the image and its image corners."""
    to_px = np.eye(3)
    to_px[:2, :2] *= _PX_PER_M
    to_px[:2, 2] = _GRASP_PX - _PX_PER_M * grasp_m
    out = []
    for poly, A in layers:
        xy = np.asarray(poly.exterior.coords)[:-1]
        A_inv = np.linalg.inv(A)
        out.append({"flat_m": np.round((A_inv[:2, :2] @ xy.T).T + A_inv[:2, 2], 9).tolist(),
                    "to_px": np.round((to_px @ A)[:2], 9).tolist(),
                    "polygon_px": np.round(_pixels(xy, grasp_m), 3).tolist()})
    return tuple(out)


def _pixels(xy, grasp_m: np.ndarray) -> np.ndarray:
    """Image pixels of hanging-plane points (metres): G at ``_GRASP_PX``."""
    return _GRASP_PX + _PX_PER_M * (np.asarray(xy) - grasp_m)


def _edge_graph(borders: list, grasp_m: np.ndarray) -> EdgeGraph:
    """Node the visible borders and join their pieces into edges between junctions."""
    lines = [shapely.LineString(_pixels(s.coords, grasp_m)) for s, _ in borders]
    # snap-rounded noding: a border cut where a front layer covers it ends on that
    # layer's border, which is split there (a T-junction)
    noded = shapely.get_parts(shapely.union_all(lines, grid_size=_GRID_PX))
    tree = shapely.STRtree(lines)
    pieces = []  # (a, b, side)
    for seg in noded:
        xy = np.asarray(seg.coords)
        for a, b in zip(xy[:-1], xy[1:], strict=True):
            mid = shapely.Point((a + b) / 2)
            k = min(tree.query(mid, predicate="dwithin", distance=2 * _GRID_PX),
                    default=None)  # the front-most border under it (drawn first)
            if k is not None:
                pieces.append((tuple(a), tuple(b), borders[k][1]))
    at: dict = {}
    for i, (a, b, _) in enumerate(pieces):
        at.setdefault(a, []).append(i)
        at.setdefault(b, []).append(i)

    def continues(node, i, k):
        """Whether the edge runs straight on through ``node`` from piece i to piece k."""
        if len(at[node]) != 2 or pieces[i][2] != pieces[k][2]:
            return False
        u, v = (np.subtract(pieces[m][1] if pieces[m][0] == node else pieces[m][0], node)
                for m in (i, k))
        return -(u @ v) / (np.hypot(*u) * np.hypot(*v)) > np.cos(np.radians(1.0))

    used, polylines = set(), []
    for i in range(len(pieces)):
        if i in used:
            continue
        used.add(i)
        chain = [pieces[i][0], pieces[i][1]]
        for end in (1, 0):  # grow from the piece's end, then from its start
            m = i
            while True:
                node = chain[-1] if end else chain[0]
                nxt = [k for k in at[node] if k != m and k not in used]
                if not nxt or not continues(node, m, nxt[0]):
                    break
                m = nxt[0]
                used.add(m)
                a, b, _ = pieces[m]
                other = b if a == node else a
                chain = chain + [other] if end else [other] + chain
        polylines.append((np.array(chain, float), pieces[i][2]))
    ids = {}
    for pts, _ in polylines:
        for p in (pts[0], pts[-1]):
            ids.setdefault(tuple(p), len(ids))
    edges = tuple(TowelEdge(k, pts, (ids[tuple(pts[0])], ids[tuple(pts[-1])]),
                            "fold" if side is None else "hem", side)
                  for k, (pts, side) in enumerate(polylines))
    ends: dict = {}
    for e in edges:
        for j in e.junctions:
            ends.setdefault(j, []).append(e.id)
    junctions = tuple(Junction(j, np.array(xy), tuple(ends[j])) for xy, j in ids.items())
    return EdgeGraph(edges, junctions, _pixels(grasp_m, grasp_m), (640, 480))


def _random_fold(layers: list, grasp: np.ndarray, rng: np.random.Generator, *,
                 lower: bool) -> list | None:
    """Fold the stack along a random line through G, or (``lower``) lower down."""
    if lower:
        union = shapely.union_all([p for p, _ in layers])
        lo, hi = union.bounds[1], union.bounds[3]
        point = np.array([union.centroid.x,
                          rng.uniform(lo + 0.4 * (hi - lo), lo + 0.8 * (hi - lo))])
        angle = np.radians(rng.uniform(-60.0, 60.0))  # from the horizontal
        direction = np.array([np.cos(angle), np.sin(angle)])
        normal = np.array([-direction[1], direction[0]])
        lift_left = bool(normal @ (grasp - point) < 0)  # the held corner stays put
    else:
        point = grasp
        angle = np.radians(rng.uniform(-60.0, 60.0))  # from straight down
        direction = np.array([np.sin(angle), np.cos(angle)])
        lift_left = bool(rng.integers(2))
    return _fold(layers, point, direction, lift_left=lift_left,
                 to_front=bool(rng.integers(2)))


def _hangs_as_assumed(layers: list, held: tuple, width: float, height: float) -> bool:
    """Whether the lowest point is the opposite corner, with the diagonal unbroken.

    The report's premises: the lowest point is the corner opposite the held one, and
    the layer holding it covers the towel's diagonal, so no fold moved that corner
    relative to the held one (its distance from it is still the diagonal's length).
    """
    best, where, at = -np.inf, None, None
    for poly, A in layers:
        xy = np.asarray(poly.exterior.coords)
        k = int(np.argmax(xy[:, 1]))
        if xy[k, 1] > best + _EPS:
            A_inv = np.linalg.inv(A)
            best, where, at = xy[k, 1], A_inv[:2, :2] @ xy[k] + A_inv[:2, 2], xy[k]
    if where is None:
        return False
    grasp = np.array([held[0] * width, held[1] * height])  # it hangs where it was
    opposite = np.array([(1 - held[0]) * width, (1 - held[1]) * height])
    return bool(np.hypot(*(where - opposite)) < _EPS
                and abs(np.hypot(*(at - grasp)) - np.hypot(width, height)) < _EPS)
