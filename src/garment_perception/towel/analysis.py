"""One call from a hanging towel's depth image (or its edge graph) to where to grasp next.

:func:`analyse_towel` runs the depth front end
(:func:`~garment_perception.towel.edges.detect_towel_edges`), the layers and topology
(:func:`~garment_perception.towel.topology.towel_topology`), the visible corners and the
grasp proposals (:mod:`~garment_perception.towel.grasp`). :func:`analyse_edge_graph`
starts from an edge-and-junction graph instead, the way the report evaluated its
topology (edges and junctions given by hand).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import cv2
import numpy as np
import shapely

from garment_perception.errors import BadImageError, InvalidDepthError
from garment_perception.imaging.depth import depth_to_metres
from garment_perception.towel.edges import (
    EdgeDetection,
    EdgeParameters,
    detect_towel_edges,
    segment_towel,
)
from garment_perception.towel.graph import EdgeGraph
from garment_perception.towel.grasp import grasp_proposals, visible_corners
from garment_perception.towel.topology import TopologyParameters, TowelTopology, towel_topology

__all__ = ["TowelAnalysis", "analyse_edge_graph", "analyse_towel", "top_of_mask", "warm_up"]

_FARTHEST_M = 6.0  # past the range of the depth cameras a robot holds a towel before


@dataclass(frozen=True, eq=False)
class TowelAnalysis:
    """What :func:`analyse_towel` found.

    Attributes
    ----------
    topology : TowelTopology
        Layers, ranked configurations (``topology.best``), ties.
    corners : tuple of VisibleCorner
    proposals : tuple of GraspProposal
        Best first; empty only when no side leaves the lowest point.
    detection : EdgeDetection or None
        The front end's output (None from a graph).
    warnings : tuple of str
        Conditions the robot should know about (towel cut by the border, depth too
        noisy for the layers' steps or the towel farther than a depth camera reaches,
        no layer found, ties).
    seconds : dict
        Time per stage.
    """

    topology: TowelTopology
    corners: tuple
    proposals: tuple
    detection: EdgeDetection | None = None
    warnings: tuple = ()
    seconds: dict = field(default_factory=dict)

    @property
    def edge_sides(self) -> dict:
        """Edge id -> towel side or ``"fold"`` in the best configuration."""
        return self.topology.best.edge_sides

    def to_dict(self) -> dict:
        """Return the analysis as plain values (JSON-ready)."""
        return {"topology": self.topology.to_dict(),
                "edges": [{"id": e.id, "polyline": np.round(e.polyline, 2).tolist(),
                           "category": e.category(),
                           "side": self.edge_sides.get(e.id)}
                          for e in self.topology.graph.edges],
                "corners": [c.to_dict() for c in self.corners],
                "proposals": [p.to_dict() for p in self.proposals],
                "warnings": list(self.warnings),
                **({} if self.detection is None else
                   {"depth_noise_mm": round(1000 * self.detection.noise, 2),
                    "edge_jump_cm": round(100 * self.detection.jump, 2)}),
                "ms": {k: round(1000 * v, 3) for k, v in self.seconds.items()}}


def top_of_mask(mask: np.ndarray) -> np.ndarray:
    """Return the towel's topmost point ``(x, y)``: where a hanging towel is held.

    The mean column of the mask's first row, so a flat top gives its middle.

    Raises
    ------
    InvalidDepthError
        If the mask is empty.
    """
    rows = np.flatnonzero(mask.any(axis=1))
    if not len(rows):
        raise InvalidDepthError("no towel in view: the depth image has no towel pixels")
    y = rows[0]
    return np.array([np.flatnonzero(mask[y]).mean(), float(y)])


def _silhouette(mask: np.ndarray):
    """Return the towel's outline: its mask's largest outer boundary (a polygon, or None).

    The boundary pixels' centres lie half a pixel inside the towel's edge: the polygon
    is grown by that much. O(HW).
    """
    contours, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL,
                                   cv2.CHAIN_APPROX_SIMPLE)
    if not contours:
        return None
    ring = max(contours, key=cv2.contourArea).reshape(-1, 2).astype(np.float64)
    if len(ring) < 3:
        return None
    return shapely.Polygon(ring).buffer(0.5, join_style="mitre")


def _border_warning(mask: np.ndarray) -> tuple:
    sides = [name for name, edge in (("top", mask[0]), ("bottom", mask[-1]),
                                     ("left", mask[:, 0]), ("right", mask[:, -1]))
             if edge.any()]
    if not sides:
        return ()
    return (f"the towel is cut by the image border ({', '.join(sides)}): corners there "
            "may be out of view",)


def _finish(topology: TowelTopology, depth_m, K, mask, detection, warnings, seconds,
            t0) -> TowelAnalysis:
    corners = visible_corners(topology, depth_m=depth_m, K=K, mask=mask)
    proposals = grasp_proposals(topology, corners, depth_m=depth_m, K=K, mask=mask)
    if not topology.layers:
        warnings = (*warnings, "no triangular or quadrangular layer found: sides named "
                    "from the edges at the grasp and lowest points only")
    if topology.ties:
        warnings = (*warnings, f"the best configuration is tied with {topology.ties} other")
    if topology.fold_readings > 1:
        warnings = (*warnings, f"{len(topology.fold_models)} foldings of the unfolded towel "
                    "show the edges equally well and name the chains at G "
                    f"{topology.fold_readings} ways: the indicators chose among them")
    seconds = {**seconds, "topology_and_grasps": time.perf_counter() - t0}
    seconds["total"] = sum(v for k, v in seconds.items() if k != "total")
    return TowelAnalysis(topology, corners, proposals, detection, warnings, seconds)


def analyse_towel(depth, K=None, grasp_pixel=None, *, mask=None, up=None,
                  edge_params: EdgeParameters | None = None,
                  params: TopologyParameters | None = None,
                  working_width: int | None = 640) -> TowelAnalysis:
    """Analyse one depth image of a towel hanging from one corner.

    Parameters
    ----------
    depth : ndarray of shape (H, W)
        uint16 millimetres (0 invalid) or float metres (NaN or 0 invalid).
    K : array_like of shape (3, 3), optional
        Camera intrinsics; with them the proposals carry camera-frame 3D points.
    grasp_pixel : array_like of shape (2,), optional
        Where the gripper holds the towel, ``(x, y)`` pixels (a robot knows it from its
        kinematics); by default the towel's topmost point (:func:`top_of_mask`), which
        is wrong when the gripper or arm is in view.
    mask : ndarray of shape (H, W), bool, optional
        The towel, used as given. By default
        :func:`~garment_perception.towel.edges.segment_towel` (with ``grasp_pixel``, the
        surface grown from it: a wall close behind is not the towel).
    up : array_like of shape (3,), optional
        The world's up direction in the camera frame (from the robot's kinematics or an
        IMU). The analysis reads "lowest" and "vertical" in the image, so a camera
        rolled about its optical axis is undone first: the image is turned about the
        principal point until ``up`` points to its top (exact for square pixels), read,
        and the answer turned back (pixels in the input image, 3D points in the input
        camera's frame; the edge categories in the JSON and the picture are then read
        in the input image). A camera looking down or up (``up`` with a component along
        the line of sight) is not levelled: on simulated towels seen from 13 and 27
        degrees above, levelling the image (a homography, the depth rescaled) named
        fewer sides right, not more (BENCHMARKS.md). By default the camera is taken as
        upright.
    edge_params : EdgeParameters, optional
    params : TopologyParameters, optional
    working_width : int or None, default 640
        The settings in pixels are for a VGA depth image: an image at least twice this
        wide is analysed at every ``k``-th pixel (``k = W // working_width``, with the
        intrinsics to match) and the answer is given in its own pixels. On simulated
        towels rendered at 1280 x 960 the first grasp was right as often or more (22
        against 20 of 46 development towels, 23 against 23 of 57 held-out) in half the
        time (``benchmarks/towel_resolution.py``). None analyses every pixel.

    Returns
    -------
    TowelAnalysis
        Pixels are the input image's.

    Raises
    ------
    BadImageError
        If the grasp pixel is not two finite numbers inside the image, or ``up`` is not
        a 3-vector with a component across the line of sight.
    InvalidDepthError
        If the depth image is not 2-D, has no valid pixel, or shows no towel.
    TowelTopologyError
        If the edges found cannot be read as a hanging towel (for example nothing
        reaches the grasp point).

    Examples
    --------
    A flat towel hanging from its top corner, drawn as a quadrangle of depth 1 m:

    >>> import cv2
    >>> depth = np.zeros((240, 320), np.uint16)
    >>> corners = np.array([[160, 20], [90, 100], [170, 220], [250, 150]], np.int32)
    >>> depth = cv2.fillPoly(depth, [corners], 1000)
    >>> a = analyse_towel(depth, grasp_pixel=(160, 20))
    >>> [(p.kind, p.pixel.round(-1).tolist()) for p in a.proposals]
    [('corner', [250.0, 150.0]), ('candidate', [90.0, 100.0])]
    """
    t0 = time.perf_counter()
    z = depth_to_metres(depth)
    shape = z.shape
    grasp_pixel = _checked_pixel(grasp_pixel, shape)
    turn = None if up is None else _upright_turn(up, K, shape)
    if turn is not None:  # read the upright image, then answer in this one
        A, R = turn
        upright = analyse_towel(
            _warped(z, A, float("nan")), K,
            None if grasp_pixel is None else A[:, :2] @ grasp_pixel + A[:, 2],
            mask=None if mask is None else _warped(np.asarray(mask, np.uint8), A, 0) > 0,
            edge_params=edge_params, params=params, working_width=working_width)
        answer = _turned_back(upright, A, R)
        spent = time.perf_counter() - t0 - upright.seconds.get("total", 0.0)
        return replace(answer, seconds={**answer.seconds, "upright_turn": spent,
                                        "total": time.perf_counter() - t0})
    k = 1 if working_width is None else max(1, shape[1] // int(working_width))
    if k > 1:  # pixel k * (x, y) of the input is pixel (x, y) here
        z = z[::k, ::k]
        mask = None if mask is None else np.asarray(mask, dtype=bool)[::k, ::k]
        K = None if K is None else np.diag([1.0 / k, 1.0 / k, 1.0]) @ np.asarray(K, float)
        grasp_pixel = None if grasp_pixel is None else np.asarray(grasp_pixel, float) / k
    if mask is None:
        z, m = segment_towel(z, grasp_pixel)
    else:
        m = np.asarray(mask, dtype=bool)
    if m.shape != z.shape or not m.any():
        raise InvalidDepthError("no towel in view: the mask is empty or not the depth's "
                                "shape")
    grasp = top_of_mask(m) if grasp_pixel is None else np.asarray(grasp_pixel, float)
    t1 = time.perf_counter()
    detection = detect_towel_edges(z, mask=m, grasp_pixel=grasp, params=edge_params)
    t2 = time.perf_counter()
    params = params or TopologyParameters()
    if params.fold_model_tolerance is None:  # traced edges lie a pixel or two off
        params = replace(params, fold_model_tolerance=3.0)
    topology = towel_topology(detection.graph, params=params, depth_m=z,
                              outline=_silhouette(m))
    seconds = {k: v for k, v in detection.seconds.items() if k != "total"}
    seconds["segmentation"] = seconds.get("segmentation", 0.0) + (t1 - t0)
    warnings = _border_warning(m)
    distance = float(np.median(z[m][::16]))
    if distance > _FARTHEST_M:
        warnings += (f"the towel is {distance:.0f} m away, beyond a depth camera's range: "
                     "is the depth in millimetres? (16-bit depth in units of 0.1 mm reads "
                     "ten times too far: pass float metres)",)
    if detection.jump > (edge_params or EdgeParameters()).jump:
        warnings += (f"the depth is noisy ({1000 * detection.noise:.0f} mm per pixel; a "
                     "Kinect-class camera shows that from about 1.8 m): only steps of "
                     f"{100 * detection.jump:.1f} cm or more were taken for edges, so "
                     "layers closer together are not told apart; a nearer camera sees "
                     "them",)
    if grasp_pixel is None and m[0].any():
        warnings += ("the grasp point was taken as the towel's topmost point, which is on "
                     "the image border: if the gripper or arm is in view, give the grasp "
                     "pixel",)
    result = _finish(topology, z, K, m, detection, warnings, seconds, t2)
    return result if k == 1 else _in_input_pixels(result, k, shape)


def _checked_pixel(pixel, shape: tuple):
    """Return ``pixel`` as two floats inside an image of ``shape`` (None stays None)."""
    if pixel is None:
        return None
    xy = np.asarray(pixel, dtype=np.float64).ravel()
    if xy.shape != (2,) or not np.isfinite(xy).all():
        raise BadImageError(f"the grasp pixel must be two finite numbers (x, y), got "
                            f"{pixel!r}")
    if not (0 <= xy[0] < shape[1] and 0 <= xy[1] < shape[0]):
        raise BadImageError(f"the grasp pixel ({xy[0]:g}, {xy[1]:g}) is outside the "
                            f"{shape[1]} x {shape[0]} image")
    return xy


def _upright_turn(up, K, shape: tuple):
    """Return the turn that brings ``up`` to the image's top: (2 x 3 affine, 3 x 3).

    The affine maps input pixels to upright ones about the principal point (the image
    centre without ``K``); the rotation maps input camera-frame points to the upright
    camera's. None when the camera is upright to within half a degree.
    """
    u = np.asarray(up, dtype=np.float64).ravel()
    if u.shape != (3,) or not np.isfinite(u).all() or np.hypot(u[0], u[1]) < 1e-6:
        raise BadImageError(f"up must be a 3-vector in the camera frame with a component "
                            f"across the line of sight, got {up!r}")
    phi = -np.pi / 2 - np.arctan2(u[1], u[0])  # turns (ux, uy) to (0, -1): image up
    phi = (phi + np.pi) % (2 * np.pi) - np.pi
    if abs(phi) < np.radians(0.5):
        return None
    c, s = np.cos(phi), np.sin(phi)
    R2 = np.array([[c, -s], [s, c]])
    centre = np.asarray(K, float)[:2, 2] if K is not None else \
        np.array([(shape[1] - 1) / 2, (shape[0] - 1) / 2])
    R = np.eye(3)
    R[:2, :2] = R2
    return np.hstack([R2, (centre - R2 @ centre)[:, None]]), R


def _warped(image: np.ndarray, A: np.ndarray, fill) -> np.ndarray:
    """Return ``image`` moved by the 2 x 3 affine ``A`` (nearest pixel, same size)."""
    h, w = image.shape[:2]
    return cv2.warpAffine(image, A, (w, h), flags=cv2.INTER_NEAREST,
                          borderMode=cv2.BORDER_CONSTANT, borderValue=fill)


def _turned_back(a: TowelAnalysis, A: np.ndarray, R: np.ndarray):
    """Give an analysis of the upright image (:func:`_upright_turn`) in the input's."""
    back = cv2.invertAffineTransform(A)

    def pixel(xy):
        return back[:, :2] @ xy + back[:, 2]

    t, d = a.topology, a.detection
    mask = _warped(d.mask.astype(np.uint8), back, 0) > 0
    detection = replace(d, graph=d.graph.transformed(back), mask=mask,
                        edge_pixels=_warped(d.edge_pixels.astype(np.uint8), back, 0) > 0,
                        categories=_warped(d.categories.astype(np.int16), back, -1)
                        .astype(np.int8))
    warnings = tuple(x for x in a.warnings if not x.startswith("the towel is cut by"))
    return replace(a, topology=replace(t, graph=t.graph.transformed(back)),
                   detection=detection,
                   corners=tuple(replace(c, pixel=pixel(c.pixel)) for c in a.corners),
                   proposals=tuple(replace(p, pixel=pixel(p.pixel),
                                           point=None if p.point is None else R.T @ p.point)
                                   for p in a.proposals),
                   warnings=_border_warning(mask) + warnings)


def _in_input_pixels(a: TowelAnalysis, k: int, shape: tuple) -> TowelAnalysis:
    """Give an analysis made at every ``k``-th pixel in the input image's pixels.

    The 3D points do not change; the masks repeat each pixel k x k times.
    """
    def grown(image):
        return np.repeat(np.repeat(image, k, axis=0), k, axis=1)[:shape[0], :shape[1]]

    t = a.topology
    topology = replace(t, graph=t.graph.scaled(k),
                       chains_at_grasp=tuple(replace(c, length=c.length * k)
                                             for c in t.chains_at_grasp),
                       chains_at_lowest=tuple(replace(c, length=c.length * k)
                                              for c in t.chains_at_lowest))
    d = a.detection
    detection = replace(d, graph=d.graph.scaled(k), mask=grown(d.mask),
                        edge_pixels=grown(d.edge_pixels), categories=grown(d.categories))
    return replace(a, topology=topology, detection=detection,
                   corners=tuple(replace(c, pixel=c.pixel * k) for c in a.corners),
                   proposals=tuple(replace(p, pixel=p.pixel * k) for p in a.proposals))


def analyse_edge_graph(graph: EdgeGraph, *, depth=None, K=None,
                       params: TopologyParameters | None = None) -> TowelAnalysis:
    """Analyse a hanging towel from its edge-and-junction graph (the report's protocol).

    Parameters
    ----------
    graph : EdgeGraph
        With the grasp pixel set (:func:`~garment_perception.towel.graph.read_edge_graph`
        reads one from JSON).
    depth, K : optional
        For the proposals' 3D points; the depth, in the graph's pixels, also tells folds
        from hems at the grasp point (:func:`~.indicators.fold_profile_indicator`).
    params : TopologyParameters, optional

    Returns
    -------
    TowelAnalysis

    Raises
    ------
    TowelTopologyError
        If the graph cannot be read as a hanging towel.
    """
    t0 = time.perf_counter()
    z = None if depth is None else depth_to_metres(depth)
    topology = towel_topology(graph, params=params, depth_m=z)
    return _finish(topology, z, K, None if z is None else z > 0, None, (), {}, t0)


def warm_up() -> float:
    """Load the analysis's compiled kernels now; return the seconds it took.

    The folding search's kernels are compiled once and cached on disk, but each process
    loads them when it first calls them: a few hundred milliseconds on the first frame
    that needs them, often not the first frame of a loop (a flat towel needs none). A
    camera loop calls this before its first frame, so that every frame keeps to the
    camera's period (:class:`~garment_perception.live.TowelLoop` does). It reads one
    generated towel hanging with two folds
    (:func:`~garment_perception.sim.layered.layered_towel`, rendered flat layer by
    layer), which calls every kernel the analysis of a depth image uses.

    Examples
    --------
    >>> warm_up() < 30.0
    True
    """
    from garment_perception.sim.layered import layered_towel, render_layered_towel

    t0 = time.perf_counter()
    towel = layered_towel(np.random.default_rng([0, 0]), folds=2)
    rendering, _ = render_layered_towel(towel)
    analyse_towel(rendering.depth, None, towel.graph.grasp_pixel)
    return time.perf_counter() - t0
