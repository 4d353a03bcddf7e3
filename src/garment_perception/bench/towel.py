"""The towel's depth front end against the simulator's ground-truth edge graphs.

For every simulated hanging towel in a folder (``garment simulate dataset --kind towel``),
the edges found in its depth image (exact, or through the sensor-noise model) are
compared with the visible hems and folds the simulator traced: **recall** is the share
of ground-truth edge length within ``tolerance`` pixels of a found edge, **precision**
the share of found edge length within ``tolerance`` of a true one. Time per frame is
measured stage by stage.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field, replace
from functools import partial
from pathlib import Path

import cv2
import numpy as np
import shapely
from scipy.spatial import cKDTree

from garment_perception.errors import DatasetError, GarmentPerceptionError
from garment_perception.imaging import read_image
from garment_perception.towel.edges import EdgeParameters, detect_towel_edges
from garment_perception.towel.graph import EdgeGraph, read_edge_graph
from garment_perception.towel.grasp import _point
from garment_perception.towel.indicators import (
    FOLD,
    LOWER,
    SIDE_AT_GRASP,
    SIDE_AT_LOWEST,
    UPPER,
)

__all__ = ["sample_polylines", "edge_agreement", "run_edge_benchmark", "side_names",
           "neighbour_corners", "lowest_is_opposite_corner", "opencv_baseline_seconds",
           "score_towel", "run_towel_benchmark", "without_kinds", "corner_held_towels",
           "score_scene"]


def sample_polylines(polylines, step: float = 2.0, *, directions: bool = False):
    """Points every ``step`` pixels along polylines, shape (N, 2).

    With ``directions``, also each point's segment direction (unit, shape (N, 2)).
    """
    out, heads = [], []
    for p in polylines:
        for a, b in zip(p[:-1], p[1:], strict=True):
            length = np.hypot(*(b - a))
            n = max(int(length / step), 1)
            out.append(a + (b - a) * np.linspace(0.0, 1.0, n + 1)[:, None])
            heads.append(np.tile((b - a) / max(length, 1e-12), (n + 1, 1)))
    points = np.vstack(out) if out else np.zeros((0, 2))
    if directions:
        return points, np.vstack(heads) if heads else np.zeros((0, 2))
    return points


def edge_agreement(found, truth, *, tolerance: float = 5.0) -> tuple[float, float]:
    """Recall and precision of found edges against true ones, by length.

    Parameters
    ----------
    found, truth : sequence of ndarray of shape (K, 2)
        Polylines in pixels.
    tolerance : float
        Pixels.

    Returns
    -------
    recall, precision : float
        In [0, 1]; 0 where a side has no edges.

    Examples
    --------
    >>> line = [np.array([[0.0, 0.0], [0.0, 100.0]])]
    >>> edge_agreement(line, line)
    (1.0, 1.0)
    """
    f, t = sample_polylines(found), sample_polylines(truth)
    if not len(f) or not len(t):
        return 0.0, 0.0
    recall = float((cKDTree(f).query(t)[0] <= tolerance).mean())
    precision = float((cKDTree(t).query(f)[0] <= tolerance).mean())
    return recall, precision


def run_edge_benchmark(folder, *, noisy: bool = False, tolerance: float = 5.0,
                       params: EdgeParameters | None = None) -> dict:
    """Score the depth front end on a folder of simulated hanging towels.

    Parameters
    ----------
    folder : str or path-like
        Sample folders, each with ``depth_mm.png``, ``depth_noisy_mm.png`` and
        ``edge_graph.json``.
    noisy : bool
        Use the depth through the sensor-noise model.
    tolerance : float
        Pixels, for :func:`edge_agreement`.

    Returns
    -------
    dict
        ``n``, ``recall``, ``precision`` (means over towels), ``ms_per_frame`` (median),
        ``ms_per_stage`` (medians), ``per_towel`` and ``failures``.
    """
    rows, failures, timings = [], [], []
    for sample in sorted(p for p in Path(folder).iterdir() if p.is_dir()):
        try:
            truth = read_edge_graph(sample / "edge_graph.json")
            depth = read_image(sample / ("depth_noisy_mm.png" if noisy else "depth_mm.png"))
            found = detect_towel_edges(depth, grasp_pixel=truth.grasp_pixel, params=params)
        except (GarmentPerceptionError, OSError) as exc:
            failures.append({"sample": sample.name, "error": str(exc)})
            continue
        recall, precision = edge_agreement([e.polyline for e in found.graph.edges],
                                           [e.polyline for e in truth.edges],
                                           tolerance=tolerance)
        rows.append({"sample": sample.name, "recall": recall, "precision": precision,
                     "edges_found": len(found.graph.edges), "edges_true": len(truth.edges)})
        timings.append(found.seconds)
    stages = list(timings[0]) if timings else []
    return {
        "n": len(rows), "noisy": noisy, "tolerance_px": tolerance,
        "recall": float(np.mean([r["recall"] for r in rows])) if rows else 0.0,
        "precision": float(np.mean([r["precision"] for r in rows])) if rows else 0.0,
        "ms_per_frame": 1000 * float(np.median([t["total"] for t in timings]))
        if timings else 0.0,
        "ms_per_stage": {k: 1000 * float(np.median([t[k] for t in timings])) for k in stages},
        "per_towel": rows, "failures": failures,
    }


# --- topology, corners and grasps -------------------------------------------------------

def side_names(meta: dict) -> dict | None:
    """Name the simulator's sides (``u0``, ``u1``, ``v0``, ``v1``) as towel sides.

    Relative to the corner held last (``meta["steps"][-1]["uv"]``): at the grasp corner
    the shorter side is the upper one and the other the side at the grasp point; at the
    opposite corner the shorter is the lower side and the other the side at the lowest
    point. None if the towel is not held by a corner.
    """
    ug, vg = meta["steps"][-1]["uv"]
    if ug not in (0.0, 1.0) or vg not in (0.0, 1.0):
        return None
    width, height = meta["params"]["width"], meta["params"]["height"]
    u_short = height <= width  # the u = const sides run along v, which spans height
    names = {}
    for side in ("u0", "u1", "v0", "v1"):
        axis, value = side[0], int(side[1])
        at_grasp = value == (ug if axis == "u" else vg)
        short = (axis == "u") == u_short
        names[side] = (UPPER if short else SIDE_AT_GRASP) if at_grasp \
            else (LOWER if short else SIDE_AT_LOWEST)
    return names


def neighbour_corners(meta: dict) -> list:
    """Return the two corners next to the held one: ``[(pixel, camera xyz, visible)]``."""
    ug, vg = meta["steps"][-1]["uv"]
    T = np.asarray(meta["camera"]["camera_from_world"], dtype=np.float64)
    out = []
    for mark in meta["landmarks"].values():
        if mark["uv"] in ([1.0 - ug, vg], [ug, 1.0 - vg]):
            xyz = T[:3, :3] @ np.asarray(mark["xyz"]) + T[:3, 3]
            out.append((np.asarray(mark["pixel"]), xyz, bool(mark["visible"])))
    return out


def lowest_is_opposite_corner(meta: dict, truth: EdgeGraph, *,
                              within: float = 10.0) -> bool:
    """Tell whether a simulated towel hangs as the report assumes.

    The report takes the lowest point of a towel held by a corner to be the opposite
    corner. In a physical simulation it need not be: that corner may be folded up
    behind the towel, or a fold may hang lower. True when the opposite corner is in view
    and within ``within`` pixels of the lowest point of the true visible edges.
    """
    ug, vg = meta["steps"][-1]["uv"]
    opposite = next(m for m in meta["landmarks"].values() if m["uv"] == [1 - ug, 1 - vg])
    points = np.vstack([e.polyline for e in truth.edges])
    lowest = points[np.argmax(points[:, 1])]
    return bool(opposite["visible"]) and \
        float(np.hypot(*(lowest - np.asarray(opposite["pixel"])))) <= within


class _TruthLabels:
    """Ground-truth side (or fold) of any image point: that of the nearest true edge.

    The nearest true edge running the same way (within ``parallel`` degrees) wins over a
    nearer one across it: where sides meet at a corner, a chain only a few pixels long
    lies within the tolerance of all of them, and only its direction tells which one it
    is.
    """

    def __init__(self, truth, names: dict, tolerance: float, parallel: float = 20.0):
        pts, heads, labels = [], [], []
        for e in truth.edges:
            p, d = sample_polylines([e.polyline], directions=True)
            pts.append(p)
            heads.append(d)
            labels += [names.get(e.side, FOLD) if e.kind == "hem" else FOLD] * len(p)
        self.tree = cKDTree(np.vstack(pts))
        self.heads = np.vstack(heads)
        self.labels = np.array(labels)
        self.tolerance = tolerance
        self.parallel = np.cos(np.radians(parallel))

    def chain(self, graph, chain, *, matched: bool = False) -> str:
        """Return the majority label of a chain's points.

        ``"none"`` if most lie farther than the tolerance from every true edge. With
        ``matched``, the majority of the points that lie within it, and ``"none"`` only
        when fewer than a quarter do: a chain extended to the grasp point along a hidden
        stretch is then named by its visible part.
        """
        p, heads = sample_polylines([graph.edge(e).polyline for e in chain.edges],
                                    directions=True)
        k = min(16, len(self.labels))
        d, i = self.tree.query(p, k=k, distance_upper_bound=self.tolerance)
        d, i = d.reshape(len(p), k), i.reshape(len(p), k)
        near = np.isfinite(d[:, 0])
        along = np.zeros(d.shape, dtype=bool)
        found = np.isfinite(d)
        along[found] = np.abs(np.einsum("ij,ij->i", self.heads[i[found]],
                                        np.repeat(heads, k, axis=0)[found.ravel()])) \
            >= self.parallel
        pick = np.where(along.any(axis=1), np.argmax(along, axis=1), 0)
        nearest = np.where(near, i[np.arange(len(p)), pick], 0)
        if matched:
            if near.mean() < 0.25:
                return "none"
            lab = self.labels[nearest][near]
        else:
            lab = np.where(near, self.labels[nearest], "none")
        values, counts = np.unique(lab, return_counts=True)
        return str(values[np.argmax(counts)])


def score_topology(topology, truth, names: dict, *, tolerance: float = 5.0) -> dict:
    """Score the names a topology gives the chains at L and G against the truth.

    Parameters
    ----------
    topology : TowelTopology
    truth : EdgeGraph
        The true edges, hems with their ``side``.
    names : dict
        True side name of each of the truth's sides (:func:`side_names`).
    tolerance : float
        Pixels: a found chain's point takes the name of the true edge this close.

    Returns
    -------
    dict
        ``topology_correct`` (every outline side at the lowest point named as its true
        side), ``topology_correct_matched`` (the same with each chain named by its
        points on a true edge, :class:`_TruthLabels`), ``grasp_chains`` /
        ``grasp_chains_correct`` (chains at the grasp point named right: upper, side at
        the grasp point or fold), ``strict_correct`` (both), ``edges_correct`` (both,
        a chain at G read as the upper side counting as right when it is a fold: the
        report's own reading, "E3 corresponds to the upper edge of the towel or to an
        edge created by a fold close to it"), ``ties`` and ``layers``.
    """
    labels = _TruthLabels(truth, names, tolerance)
    best = topology.best.edge_sides
    outer = [c for c in topology.chains_at_lowest if c.outer]
    at_lowest = [labels.chain(topology.graph, c) == best.get(c.edges[0]) for c in outer]
    on_edges = [labels.chain(topology.graph, c, matched=True) == best.get(c.edges[0])
                for c in outer]
    at_grasp = [(labels.chain(topology.graph, c), best.get(c.edges[0]))
                for c in topology.chains_at_grasp]
    right = [true == named for true, named in at_grasp]
    upper_or_fold = [true == named or (named == UPPER and true == FOLD)
                     for true, named in at_grasp]
    sides_at_lowest = bool(outer) and all(at_lowest)
    return {"topology_correct": sides_at_lowest,
            "topology_correct_matched": bool(outer) and all(on_edges),
            "grasp_chains": len(right), "grasp_chains_correct": int(sum(right)),
            "strict_correct": sides_at_lowest and all(right),
            "edges_correct": sides_at_lowest and all(upper_or_fold),
            "ties": topology.ties, "layers": len(topology.layers)}


def score_arrangement(topology, meta: dict, *, overlap: float = 0.5) -> bool | None:
    """Tell whether the best layer arrangement puts every layer on its true half.

    For towels whose layers are known (``meta["pieces"]``, written by
    :mod:`garment_perception.sim.layered`). Each found layer is the true layer whose
    whole outline it matches best (the largest intersection over union; a layer behind
    flaps is found whole, its edges running on behind them), provided at least
    ``overlap`` of it lies inside that outline. Unfolded about
    the true diagonal layer (the piece holding the lowest corner, mapped to the image as
    it hangs), every other true layer lies on one image side of the diagonal: its half.
    The arrangement is right when its diagonal layer is the true one and every other
    layer it places is on its true half (found layers that are parts of the diagonal
    layer are not scored).

    Returns
    -------
    bool or None
        None when there is nothing to score: no known layers, no arrangement, or no
        layer besides the diagonal one.
    """
    pieces = meta.get("pieces")
    best = topology.arrangements[0] if topology.arrangements else None
    if not pieces or best is None or not best.left + best.right:
        return None
    width, height = meta["params"]["width"], meta["params"]["height"]
    ug, vg = meta["steps"][-1]["uv"]
    L_flat = np.array([(1 - ug) * width, (1 - vg) * height])
    G = topology.graph.junction(topology.grasp).xy
    L = topology.graph.junction(topology.lowest).xy
    flats = [shapely.Polygon(p["flat_m"]).buffer(0) for p in pieces]
    holding = [k for k, poly in enumerate(flats)
               if poly.buffer(1e-6).covers(shapely.Point(L_flat))]
    if not holding:
        return None
    diag = holding[0]  # the front-most piece at the lowest corner
    A = np.asarray(pieces[diag]["to_px"])
    axis = L - G

    def half(k):
        c = np.asarray(flats[k].centroid.coords[0])
        rel = A[:, :2] @ c + A[:, 2] - G
        return "left" if axis[0] * rel[1] - axis[1] * rel[0] > 0 else "right"

    outlines = [shapely.Polygon(p["polygon_px"]).buffer(0) for p in pieces]

    def match(i):
        found = shapely.Polygon(topology.layers[i].polygon(topology.graph)).buffer(0)
        if found.area <= 0:
            return None
        iou = [shapely.intersection(found, o).area / shapely.union(found, o).area
               for o in outlines]
        k = int(np.argmax(iou))
        inside = shapely.intersection(found, outlines[k]).area / found.area
        return k if inside >= overlap else None

    if match(best.diagonal) != diag:
        return False
    placed = [(match(i), name) for name, run in (("left", best.left), ("right", best.right))
              for i in run]
    return all(k is not None and half(k) == name for k, name in placed if k != diag)


def score_towel(analysis, truth, meta: dict, depth_m, *, tolerance: float = 5.0,
                reach_m: float = 0.05) -> dict:
    """Score one analysis against the simulator's truth.

    Returns
    -------
    dict
        Those of :func:`score_topology`, and ``corner_errors_px`` /
        ``corner_errors_m`` (each true visible neighbour corner to the nearest found
        one), ``lowest_is_corner`` (:func:`lowest_is_opposite_corner`),
        ``grasp_success`` (the first proposal within ``reach_m`` of a true neighbouring
        corner, in 3D), ``proposal_kind``, ``grasp_any`` (some proposal
        within ``reach_m``: what a perfect ranking of the proposals would reach) and
        ``neighbour_visible`` (a neighbouring corner in view).
    """
    row = score_topology(analysis.topology, truth, side_names(meta), tolerance=tolerance)
    K = np.asarray(meta["camera"]["K"], dtype=np.float64)
    truth_corners = neighbour_corners(meta)
    found = [c for c in analysis.corners if c.name not in ("grasp", "lowest")]
    err_px, err_m = [], []
    for pixel, xyz, visible in truth_corners:
        if not visible or not found:
            continue
        near = min(found, key=lambda c: np.hypot(*(c.pixel - pixel)))
        err_px.append(float(np.hypot(*(near.pixel - pixel))))
        p3 = _point(near.pixel, depth_m, K, None)
        if p3 is not None:
            err_m.append(float(np.linalg.norm(p3 - xyz)))
    hits = []
    for proposal in analysis.proposals:
        p3 = proposal.point if proposal.point is not None \
            else _point(proposal.pixel, depth_m, K, None)
        hits.append(p3 is not None and min(
            float(np.linalg.norm(p3 - xyz)) for _, xyz, _ in truth_corners) <= reach_m)
    return {**row, "lowest_is_corner": lowest_is_opposite_corner(meta, truth),
            "corner_errors_px": err_px, "corner_errors_m": err_m,
            "grasp_success": bool(hits and hits[0]),
            "proposal_kind": analysis.proposals[0].kind if analysis.proposals else None,
            "grasp_any": any(hits),
            "neighbour_visible": any(visible for _, _, visible in truth_corners)}


def corner_held_towels(folder):
    """Yield each corner-held towel of a folder: ``(folder, meta, truth graph, gt.npz)``.

    The samples of a ``garment simulate dataset --kind towel`` folder in name order,
    passing over those not held by a corner. For the benchmark scripts that render the
    simulated scenes again (``gt.npz`` holds the mesh and the camera).
    """
    for sample in sorted(p for p in Path(folder).iterdir() if p.is_dir()):
        meta = json.loads((sample / "meta.json").read_text(encoding="utf-8"))
        if meta.get("garment") != "towel" or side_names(meta) is None:
            continue
        yield (sample, meta, read_edge_graph(sample / "edge_graph.json"),
               np.load(sample / "gt.npz"))


def score_scene(depth_m, truth: EdgeGraph, meta: dict, exact_m, *, label: str,
                **analyse) -> tuple[bool, bool]:
    """Analyse a scene rendered again: (sides at L right, first grasp within 5 cm).

    For the benchmark scripts: ``analyse_towel(depth_m, meta's K, truth's grasp pixel,
    **analyse)`` scored by :func:`score_towel` against ``truth`` with the exact depth
    ``exact_m``. An analysis that stops with a library error is a miss, printed after
    ``label``.
    """
    from garment_perception.towel.analysis import analyse_towel

    try:
        a = analyse_towel(depth_m, meta["camera"]["K"], truth.grasp_pixel, **analyse)
    except GarmentPerceptionError as exc:
        print(f"{label}: {exc}")
        return False, False
    row = score_towel(a, truth, meta, exact_m)
    return row["topology_correct"], row["grasp_success"]


def without_kinds(graph: EdgeGraph) -> EdgeGraph:
    """Return the graph with its hem and fold labels (and true sides) removed."""
    edges = tuple(replace(e, kind=None, side=None) for e in graph.edges)
    return EdgeGraph(edges, graph.junctions, graph.grasp_pixel, graph.image_size)


def _share(rows: list, key: str) -> float | None:
    """Return the share of rows where ``key`` is true (None without rows)."""
    return sum(r[key] for r in rows) / len(rows) if rows else None


def opencv_baseline_seconds(depth_m: np.ndarray) -> float:
    """Time OpenCV's plain depth-edge pipeline on a frame, for speed ratios.

    The classical start of the report's method in OpenCV alone: a 5 x 5 Gaussian blur of
    the depth (float32, scaled to 8 bits over its valid range), Canny edges and the
    probabilistic Hough transform (1 px, 1 degree, 20 votes, runs of 10 px, gaps of
    3 px). The same frame always takes the same work, so its time measures the machine
    as it was at that moment. O(H W) plus the Hough votes.
    """
    z = np.nan_to_num(np.asarray(depth_m, dtype=np.float32))
    t0 = time.perf_counter()
    blurred = cv2.GaussianBlur(z, (5, 5), 0)
    image = cv2.normalize(blurred, None, 0, 255, cv2.NORM_MINMAX).astype(np.uint8)
    edges = cv2.Canny(image, 20, 60)
    cv2.HoughLinesP(edges, 1, np.pi / 180, 20, minLineLength=10, maxLineGap=3)
    return time.perf_counter() - t0


@dataclass
class _Job:
    """One sample of :func:`run_towel_benchmark`: its inputs and its timed runs."""

    name: str
    meta: dict
    truth: EdgeGraph
    exact: np.ndarray | None
    run: object  # () -> TowelAnalysis
    frame: np.ndarray | None  # the depth analysed, for the OpenCV baseline
    analysis: object = None  # the fastest TowelAnalysis so far
    baseline: float = float("inf")
    ratios: list = field(default_factory=list)  # each pass's analysis over its baseline

    def time(self) -> None:
        """Run the analysis (keeping the faster), then the baseline right after it.

        The two run back to back, so their ratio holds when the machine slows down for
        a while (a ratio of the fastest analysis to the fastest baseline can take them
        from different passes, one of them in a slow spell).
        """
        analysis = self.run()
        if self.analysis is None or analysis.seconds["total"] < self.analysis.seconds["total"]:
            self.analysis = analysis
        if self.frame is not None:
            baseline = opencv_baseline_seconds(self.frame)
            self.baseline = min(self.baseline, baseline)
            self.ratios.append(analysis.seconds["total"] / baseline)


def run_towel_benchmark(folder, *, from_graph: bool = False, noisy: bool = False,
                        with_kinds: bool = False, tolerance: float = 5.0,
                        params=None, edge_params=None, repeat: int = 1) -> dict:
    """Run the whole towel analysis on a folder of simulated hanging towels.

    Parameters
    ----------
    folder : str or path-like
        ``garment simulate dataset --kind towel`` output, or ``--kind towel-layered``
        (edge graphs alone: only with ``from_graph``, and with no grasp scores).
    from_graph : bool
        Start from the simulator's edge graph (the report's protocol: edges and
        junctions given) instead of the depth image.
    noisy : bool
        Depth through the sensor-noise model (ignored with ``from_graph``).
    with_kinds : bool
        With ``from_graph``: keep the graph's hem and fold labels. Without, the graph
        gives edges and junctions only, as in the report's protocol (its hand-drawn
        edges did not say which were folds).
    tolerance : float
        Pixels: a found edge takes the side of the true edge this close.
    params : TopologyParameters, optional
    edge_params : EdgeParameters, optional
        For the depth front end (not used with ``from_graph``).
    repeat : int, default 1
        Passes over the set: each sample's time is its fastest run's (as ``timeit``
        does: the slower runs measure the machine's other work; on a shared virtual
        machine the first seconds of a run can take half as long again). The answers
        are the same each time.

    Returns
    -------
    dict
        ``n``, ``from_graph``, ``noisy``, ``with_kinds``, ``repeat``, ``fold_model``
        (whether the folding search was on: ``params.fold_model``), ``fold_model_folds``
        and ``fold_model_budget`` (its depth and cap), ``jump_sigmas``
        (``edge_params.jump_sigmas``), ``jump_raised`` (frames whose depth step for an
        edge was raised above ``edge_params.jump`` by their noise), ``topology_correct``
        (count), ``topology_rate``,
        ``topology_correct_matched`` (count, chains named by their points on a true
        edge), ``ties``,
        ``strict_correct``, ``edges_correct`` (:func:`score_topology`),
        ``lowest_is_corner`` and ``topology_correct_lowest_is_corner``
        (counts: the towels that hang as the report assumes, and of those the ones with
        the sides at the lowest point right; None without depth images),
        ``grasp_chain_rate``, ``corner_error_px`` and
        ``corner_error_cm`` (medians), ``corners_found`` (share of visible true
        neighbour corners within 15 px of a found one), ``grasp_success_rate``,
        ``grasp_success_by_kind``, ``grasp_any_rate`` (some proposal within 5 cm),
        ``neighbour_visible_rate`` (a neighbouring corner in view; these four over the
        samples with a depth image, None without any), ``arrangement_scored``,
        ``arrangement_correct`` and ``configuration_correct`` (only for sets whose
        layers are known: :func:`score_arrangement`, :func:`_arrangement_counts`),
        ``by_folds`` (the same counts per number of folds, for the layered sets:
        :func:`_fold_counts`),
        ``ms_per_frame`` (median over the samples of each one's fastest run),
        ``ms_per_frame_p95`` and ``ms_per_frame_max`` (the slow tail of the same),
        ``ms_per_stage``, ``baseline_ms_per_frame`` (the median of each frame's
        fastest :func:`opencv_baseline_seconds`), ``ratio_to_baseline``,
        ``ratio_to_baseline_p95`` and ``ratio_to_baseline_max`` (from depth: each
        frame's ratio is the median over the passes of its analysis time over the
        baseline run on it right after; these stay put when the machine slows down;
        None from graphs),
        ``repeat``, ``per_towel`` (each sample's scores, its ``ms`` and, from depth,
        its ``ratio_to_baseline``, ``depth_noise_mm`` and ``edge_jump_cm``), ``skipped``
        (not held by a corner)
        and ``failures``.
    """
    from garment_perception.imaging.depth import depth_to_metres
    from garment_perception.towel.analysis import analyse_edge_graph, analyse_towel
    from garment_perception.towel.topology import TopologyParameters

    samples = sorted(p for p in Path(folder).iterdir() if p.is_dir())
    if not from_graph and samples and not any((p / "depth_mm.png").exists()
                                               for p in samples):
        raise DatasetError(f"no depth images in {folder}: a set of edge graphs alone "
                           "is read with --from-graph")
    jobs, failures, skipped = [], [], []
    for sample in samples:
        try:
            meta = json.loads((sample / "meta.json").read_text(encoding="utf-8"))
            if meta.get("garment") != "towel":
                skipped.append({"sample": sample.name, "reason": "not a towel"})
                continue
            if side_names(meta) is None:
                skipped.append({"sample": sample.name, "reason": "not held by a corner"})
                continue
            truth = read_edge_graph(sample / "edge_graph.json")
            given = truth if with_kinds else without_kinds(truth)
            if "camera" not in meta:  # a set of edge graphs alone (`--kind towel-layered`)
                if not from_graph:
                    raise DatasetError("no depth camera in meta.json: this sample is an "
                                       "edge graph only (use --from-graph)")
                exact = None
                run = partial(analyse_edge_graph, given, params=params)
            else:
                K = np.asarray(meta["camera"]["K"], dtype=np.float64)
                exact = depth_to_metres(read_image(sample / "depth_mm.png"))
                if from_graph:
                    run = partial(analyse_edge_graph, given, depth=exact, K=K, params=params)
                else:
                    depth_m = exact if not noisy else \
                        depth_to_metres(read_image(sample / "depth_noisy_mm.png"))
                    run = partial(analyse_towel, depth_m, K, truth.grasp_pixel,
                                  params=params, edge_params=edge_params)
            frame = None if from_graph or exact is None else depth_m
            job = _Job(sample.name, meta, truth, exact, run, frame)
            job.time()  # the first pass, on reading: a sample that fails is left out
            jobs.append(job)
        except (GarmentPerceptionError, OSError, ValueError) as exc:
            failures.append({"sample": sample.name, "error": str(exc)})
    for _ in range(max(1, int(repeat)) - 1):  # each sample's fastest run is kept
        for job in jobs:
            job.time()
    rows, timings, ratios, baselines = [], [], [], []
    for job in jobs:
        analysis = job.analysis
        if job.frame is not None:
            baselines.append(job.baseline)
            ratios.append(float(np.median(job.ratios)))
        row = score_towel(analysis, job.truth, job.meta, job.exact, tolerance=tolerance) \
            if job.exact is not None else \
            score_topology(analysis.topology, job.truth, side_names(job.meta),
                           tolerance=tolerance)
        if job.exact is None or "pieces" in job.meta:  # the layered towels
            row["arrangement_correct"] = score_arrangement(analysis.topology, job.meta)
        folds = job.meta.get("params", {}).get("folds")  # known for the layered sets
        d = analysis.detection  # from depth: the noise seen and the step taken for an edge
        rows.append({"sample": job.name, **({} if folds is None else {"folds": folds}),
                     **row, "ms": 1000 * analysis.seconds["total"],
                     **({"ratio_to_baseline": ratios[-1]} if job.frame is not None
                        else {}),
                     **({} if d is None else {"depth_noise_mm": 1000 * d.noise,
                                              "edge_jump_cm": 100 * d.jump})})
        timings.append(analysis.seconds)
    n = len(rows)
    scored = [r for r in rows if "grasp_success" in r]  # those with a depth image
    px = [e for r in scored for e in r["corner_errors_px"]]
    cm = [100 * e for r in scored for e in r["corner_errors_m"]]
    chains = sum(r["grasp_chains"] for r in rows)
    stages = list(timings[0]) if timings else []
    searched = params or TopologyParameters()
    edges = edge_params or EdgeParameters()
    return {
        "n": n, "from_graph": from_graph, "noisy": noisy and not from_graph,
        "with_kinds": with_kinds and from_graph, "repeat": max(1, int(repeat)),
        "fold_model": searched.fold_model, "fold_model_folds": searched.fold_model_folds,
        "fold_model_budget": searched.fold_model_budget,
        "jump_sigmas": edges.jump_sigmas,
        "jump_raised": sum(r["edge_jump_cm"] > 100 * edges.jump
                           for r in rows if "edge_jump_cm" in r),
        "topology_correct": sum(r["topology_correct"] for r in rows),
        "topology_rate": sum(r["topology_correct"] for r in rows) / n if n else 0.0,
        "topology_correct_matched": sum(r["topology_correct_matched"] for r in rows),
        "ties": sum(r["ties"] > 0 for r in rows),
        "strict_correct": sum(r["strict_correct"] for r in rows),
        "edges_correct": sum(r["edges_correct"] for r in rows),
        "lowest_is_corner": sum(r["lowest_is_corner"] for r in scored) if scored else None,
        "topology_correct_lowest_is_corner": sum(r["topology_correct"] for r in scored
                                                 if r["lowest_is_corner"])
        if scored else None,
        "grasp_chain_rate": sum(r["grasp_chains_correct"] for r in rows) / chains
        if chains else 0.0,
        "corner_error_px": float(np.median(px)) if px else None,
        "corner_error_cm": float(np.median(cm)) if cm else None,
        "corners_found": float(np.mean([e <= 15 for e in px])) if px else 0.0,
        "grasp_success_rate": _share(scored, "grasp_success"),
        "grasp_success_by_kind": {
            kind: [sum(r["proposal_kind"] == kind for r in scored),
                   sum(r["grasp_success"] for r in scored if r["proposal_kind"] == kind)]
            for kind in sorted({r["proposal_kind"] for r in scored} - {None})},
        "grasp_any_rate": _share(scored, "grasp_any"),
        "neighbour_visible_rate": _share(scored, "neighbour_visible"),
        "ms_per_frame": 1000 * float(np.median([t["total"] for t in timings]))
        if timings else 0.0,
        # a camera loop waits for the slow frames too
        "ms_per_frame_p95": 1000 * float(np.percentile([t["total"] for t in timings], 95))
        if timings else 0.0,
        "ms_per_frame_max": 1000 * max((t["total"] for t in timings), default=0.0),
        "ms_per_stage": {k: 1000 * float(np.median([t[k] for t in timings])) for k in stages},
        "baseline_ms_per_frame": 1000 * float(np.median(baselines)) if baselines else None,
        "ratio_to_baseline": float(np.median(ratios)) if ratios else None,
        "ratio_to_baseline_p95": float(np.percentile(ratios, 95)) if ratios else None,
        "ratio_to_baseline_max": max(ratios) if ratios else None,
        **_arrangement_counts(rows), **_fold_counts(rows),
        "per_towel": rows, "skipped": skipped, "failures": failures,
    }


def _fold_counts(rows: list) -> dict:
    """``by_folds``: the counts per number of folds, where every towel's is known.

    For each number of folds, ``n``, ``topology_correct`` and, where the layers are
    known, ``configuration_correct`` (the layered towels; {} for other sets).
    """
    if not rows or any("folds" not in r for r in rows):
        return {}
    out = {}
    for k in sorted({r["folds"] for r in rows}):
        some = [r for r in rows if r["folds"] == k]
        out[str(k)] = {"n": len(some),
                       "topology_correct": sum(r["topology_correct"] for r in some)}
        whole = _arrangement_counts(some).get("configuration_correct")
        if whole is not None:
            out[str(k)]["configuration_correct"] = whole
    return {"by_folds": out}


def _arrangement_counts(rows: list) -> dict:
    """``arrangement_scored``, ``arrangement_correct`` and ``configuration_correct``.

    Only where the layers are known. ``configuration_correct`` is the report's "correct
    topological connection of the layers and correspondence with the edges of the
    towel": ``edges_correct``, and the arrangement right where one is scored.
    """
    scored = [r["arrangement_correct"] for r in rows
              if r.get("arrangement_correct") is not None]
    if not any("arrangement_correct" in r for r in rows):
        return {}
    return {"arrangement_scored": len(scored), "arrangement_correct": sum(scored),
            "configuration_correct": sum(r["edges_correct"]
                                         and r["arrangement_correct"] is not False
                                         for r in rows)}
