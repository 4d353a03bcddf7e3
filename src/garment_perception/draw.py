"""Pictures of results, as RGB arrays (write them with :func:`save_image`)."""

from __future__ import annotations

import textwrap
from pathlib import Path

import cv2
import numpy as np

from garment_perception.errors import BadImageError

__all__ = ["draw_match", "draw_classification", "draw_confusion", "draw_contour_sheet",
           "draw_fold", "draw_parse", "save_image"]


def draw_match(match, *, size: int = 360, every: int = 3, title: str | None = None):
    """Draw two matched outlines side by side with lines between corresponding points.

    Parameters
    ----------
    match : garment_perception.shape.Match
        The result of :func:`garment_perception.shape.match`.
    size : int
        Side in pixels of each shape's panel.
    every : int
        Draw every ``every``-th correspondence, so the lines stay readable.
    title : str, optional
        Caption; by default the method and the cost.

    Returns
    -------
    ndarray of shape (size + 40, 2 * size, 3), uint8
        RGB picture. Correspondence lines are coloured by position along shape B.
    """
    h, w = size + 40, 2 * size
    canvas = np.full((h, w, 3), 255, np.uint8)
    placed = [_fit(match.points_a, size, 0), _fit(match.points_b, size, size)]
    cv2.line(canvas, (size, 10), (size, size - 10), (200, 200, 200), 1)
    for pts in placed:
        cv2.polylines(canvas, [_fixed(pts)], True, (60, 60, 60), 2, cv2.LINE_AA, shift=4)
    pairs = match.pairs[:: max(1, every)]
    for k, (i, j) in enumerate(pairs):
        hue = int(170 * k / max(1, len(pairs)))
        colour = cv2.cvtColor(np.uint8([[[hue, 220, 210]]]), cv2.COLOR_HSV2RGB)[0, 0].tolist()
        pa, pb = placed[0][i], placed[1][j]
        cv2.line(canvas, tuple(_fixed(pa)[0, 0]), tuple(_fixed(pb)[0, 0]), colour, 1,
                 cv2.LINE_AA, shift=4)
        for p in (pa, pb):
            cv2.circle(canvas, tuple(_fixed(p)[0, 0]), 3 * 16, colour, -1, cv2.LINE_AA, shift=4)
    if title is None:
        flip = ", mirrored" if match.mirrored else ""
        title = f"{match.method}: cost {match.cost:.4f}{flip}"
    cv2.putText(canvas, title, (10, h - 14), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (0, 0, 0), 1,
                cv2.LINE_AA)
    return canvas


def draw_classification(image, result, *, mask=None, every: int = 4):
    """Draw a classification on the photo: mask, outline, matched prototype, correspondences.

    The prototype is placed onto the garment by the similarity transform (rotation,
    uniform scale, shift) that best maps its matched points onto the garment's.

    Parameters
    ----------
    image : ndarray of shape (H, W, 3) uint8 or (H, W) bool
        The photo (or the mask alone).
    result : garment_perception.recognition.Classification
        What :func:`~garment_perception.recognition.classify` returned.
    mask : ndarray of shape (H, W), bool, optional
        The garment mask, tinted.
    every : int
        Draw every ``every``-th correspondence line.

    Returns
    -------
    ndarray of shape (H, W, 3), uint8
        RGB picture: outline green, prototype magenta, correspondences yellow.
    """
    img = np.asarray(image)
    canvas = (np.where(img, 255, 0).astype(np.uint8)[:, :, None].repeat(3, 2)
              if img.ndim == 2 else img[:, :, :3].astype(np.uint8).copy())
    if mask is not None:
        m = np.asarray(mask, dtype=bool)
        canvas[~m] = (canvas[~m] * 0.45).astype(np.uint8)
    width = max(1, round(max(canvas.shape[:2]) / 250))
    cv2.polylines(canvas, [_fixed(result.contour.points)], True, (40, 220, 40), width,
                  cv2.LINE_AA, shift=4)
    placed = _placed_prototype(result)
    if placed is not None:
        cv2.polylines(canvas, [_fixed(placed)], True, (230, 40, 230), width, cv2.LINE_AA,
                      shift=4)
        for i, j in result.pairs[:: max(1, every)]:
            cv2.line(canvas, tuple(_fixed(result.points[i])[0, 0]),
                     tuple(_fixed(placed[j])[0, 0]), (250, 220, 0), 1, cv2.LINE_AA, shift=4)
    flip = ", mirrored" if result.mirrored else ""
    text = f"{result.label} ({result.method} cost {result.cost:.3f}{flip})"
    scale = max(0.5, canvas.shape[1] / 900)
    for colour, thick in (((0, 0, 0), 4), ((255, 255, 255), 1)):
        cv2.putText(canvas, text, (8, round(28 * scale)), cv2.FONT_HERSHEY_SIMPLEX, scale,
                    colour, thick, cv2.LINE_AA)
    return canvas


def draw_fold(image, detection, *, move=None, prototype=None, panel: int = 260):
    """Draw a fold detection: the folded prototype on the garment, the axis, the flap.

    Parameters
    ----------
    image : ndarray of shape (H, W, 3) uint8 or (H, W) bool
        The photo or mask the outline came from.
    detection : garment_perception.folding.FoldDetection
    move : garment_perception.folding.UnfoldingMove, optional
        Drawn as an arrow from the grasp to the place point.
    prototype : Contour, optional
        The unfolded prototype; drawn with the axis on it in a panel on the right.
    panel : int
        Side in pixels of that panel.

    Returns
    -------
    ndarray of shape (H, W + panel, 3) or (H, W, 3), uint8
        RGB picture: observed outline green, folded prototype magenta, flap tinted
        orange, fold line red, move yellow.
    """
    img = np.asarray(image)
    canvas = (np.where(img, 255, 0).astype(np.uint8)[:, :, None].repeat(3, 2)
              if img.ndim == 2 else img[:, :, :3].astype(np.uint8).copy())
    width = max(1, round(max(canvas.shape[:2]) / 250))
    if detection.folded and len(detection.flap_region):
        tint = canvas.copy()
        flap = move.flap if move is not None else detection.flap_region
        cv2.fillPoly(tint, [_fixed(flap)], (255, 150, 40), cv2.LINE_AA, shift=4)
        canvas = cv2.addWeighted(canvas, 0.6, tint, 0.4, 0)
        cv2.polylines(canvas, [_fixed(detection.predicted)], True, (230, 40, 230), width,
                      cv2.LINE_AA, shift=4)
    cv2.polylines(canvas, [_fixed(detection.contour.points)], True, (40, 220, 40), width,
                  cv2.LINE_AA, shift=4)
    if len(detection.observed_axis) == 2:
        a, b = _fixed(detection.observed_axis)[:, 0]
        cv2.line(canvas, tuple(a), tuple(b), (230, 30, 30), 2 * width, cv2.LINE_AA, shift=4)
    if move is not None:
        g, p = _fixed(np.array([move.grasp, move.place]))[:, 0]
        cv2.arrowedLine(canvas, tuple(g), tuple(p), (250, 220, 0), 2 * width, cv2.LINE_AA,
                        shift=4, tipLength=0.08)
    text = (f"{detection.label}: fold (cost {detection.cost:.3f})" if detection.folded
            else f"{detection.label}: no fold ({detection.reason})")
    scale = max(0.5, canvas.shape[1] / 900)
    for colour, thick in (((0, 0, 0), 4), ((255, 255, 255), 1)):
        cv2.putText(canvas, text, (8, round(28 * scale)), cv2.FONT_HERSHEY_SIMPLEX, scale,
                    colour, thick, cv2.LINE_AA)
    if prototype is None:
        return canvas
    side = np.full((canvas.shape[0], panel, 3), 255, np.uint8)
    pts = np.asarray(prototype.points, dtype=np.float64)
    lo, span = pts.min(axis=0), max(float(np.ptp(pts, axis=0).max()), 1e-9)
    fit = (panel - 20) / span

    def place(q):
        return (np.asarray(q, dtype=np.float64) - lo) * fit + 10

    cv2.polylines(side, [_fixed(place(pts))], True, (60, 60, 60), 2, cv2.LINE_AA, shift=4)
    if len(detection.axis_segment) == 2:
        a, b = _fixed(place(detection.axis_segment))[:, 0]
        cv2.line(side, tuple(a), tuple(b), (230, 30, 30), 2, cv2.LINE_AA, shift=4)
    cv2.putText(side, "fold on the prototype", (8, canvas.shape[0] - 12),
                cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 0, 0), 1, cv2.LINE_AA)
    return np.hstack([canvas, side])


def _placed_prototype(result):
    """Move the prototype's sample points onto the garment by a fitted similarity."""
    if len(result.pairs) < 3:
        return None
    src = result.prototype_points[result.pairs[:, 1]].astype(np.float32)
    dst = result.points[result.pairs[:, 0]].astype(np.float32)
    transform, _ = cv2.estimateAffinePartial2D(src, dst, method=cv2.LMEDS)
    if transform is None:
        return None
    return result.prototype_points @ transform[:, :2].T + transform[:, 2]


def draw_confusion(matrix, labels, *, cell: int = 70, title: str = ""):
    """Draw a confusion matrix (rows: true type, columns: predicted), counts in the cells.

    Parameters
    ----------
    matrix : array_like of shape (R, C), int
        Counts; rows are true labels (the first R of ``labels``), columns predictions.
    labels : sequence of str
        Column labels (C of them); rows use the first R.
    cell : int
        Cell side in pixels.
    title : str
        Caption above the matrix.

    Returns
    -------
    ndarray, uint8
        RGB picture, cells shaded by the fraction of their row.
    """
    m = np.asarray(matrix, dtype=float)
    rows, cols = m.shape
    left, top = 130, 60
    canvas = np.full((top + rows * cell + 20, left + cols * cell + 20, 3), 255, np.uint8)
    frac = m / np.maximum(m.sum(axis=1, keepdims=True), 1)
    font = cv2.FONT_HERSHEY_SIMPLEX
    for r in range(rows):
        for c in range(cols):
            x, y = left + c * cell, top + r * cell
            shade = int(255 - 200 * frac[r, c])
            colour = (shade, shade, 255) if r != c else (shade, 255, shade)
            cv2.rectangle(canvas, (x, y), (x + cell - 2, y + cell - 2), colour, -1)
            cv2.putText(canvas, str(int(m[r, c])), (x + 8, y + cell // 2 + 6), font, 0.6,
                        (0, 0, 0), 1, cv2.LINE_AA)
        cv2.putText(canvas, labels[r][:12], (6, top + r * cell + cell // 2 + 6), font, 0.5,
                    (0, 0, 0), 1, cv2.LINE_AA)
    for c in range(cols):
        cv2.putText(canvas, labels[c][:9], (left + c * cell + 2, top - 8), font, 0.45,
                    (0, 0, 0), 1, cv2.LINE_AA)
    cv2.putText(canvas, title or "rows: true type, columns: predicted", (6, 20), font, 0.5,
                (0, 0, 0), 1, cv2.LINE_AA)
    return canvas


def draw_contour_sheet(contours, labels, *, size: int = 110, columns: int = 8):
    """Draw outlines as thumbnails, one row per label.

    Returns
    -------
    ndarray, uint8
        RGB picture; each row starts with its label.
    """
    by_label = {}
    for c, lab in zip(contours, labels, strict=True):
        by_label.setdefault(lab, []).append(c)
    lines = []
    for lab, items in sorted(by_label.items()):
        for start in range(0, len(items), columns):
            lines.append((lab if start == 0 else "", items[start:start + columns]))
    canvas = np.full((len(lines) * size, 110 + columns * size, 3), 255, np.uint8)
    for r, (lab, items) in enumerate(lines):
        cv2.putText(canvas, lab, (6, r * size + size // 2), cv2.FONT_HERSHEY_SIMPLEX, 0.5,
                    (0, 0, 0), 1, cv2.LINE_AA)
        for k, c in enumerate(items):
            pts = _fit(c.points, size, 110 + k * size) + [0, r * size]
            cv2.polylines(canvas, [_fixed(pts)], True, (40, 40, 160), 2, cv2.LINE_AA, shift=4)
    return canvas


def draw_parse(image, result, *, truth=None, panel: int = 300):
    """Draw a grammar parse: primitives by kind, the roles, hidden parts, and the tree.

    Parameters
    ----------
    image : ndarray of shape (H, W, 3) uint8 or (H, W) bool
        The photo or mask the outline came from.
    result : garment_perception.grammar.GarmentParse
    truth : dict, optional
        Landmark name -> ``(x, y)``: annotated landmarks, drawn as white crosses.
    panel : int
        Width in pixels of the parse-tree panel on the right.

    Returns
    -------
    ndarray of shape (H, W + panel, 3), uint8
        Simplified outline grey, Pis green (bound ones thick), Lambdas red, landmarks
        yellow dots, predicted hidden parts magenta with a circle of one standard
        deviation; the tree as indented text on the right.
    """
    img = np.asarray(image)
    canvas = (np.where(img, 200, 40).astype(np.uint8)[:, :, None].repeat(3, 2)
              if img.ndim == 2 else img[:, :, :3].astype(np.uint8).copy())
    h = canvas.shape[0]
    width = max(1, round(max(canvas.shape[:2]) / 300))
    ps = result.primitives
    cv2.polylines(canvas, [_fixed(ps.polygon)], True, (160, 160, 160), width, cv2.LINE_AA,
                  shift=4)
    bound = {id(p) for p in result.roles.values()}
    for p in ps.primitives:
        thick = width * (3 if id(p) in bound else 1)
        if p.kind == "pi":
            cv2.polylines(canvas, [_fixed(p.corners)], False, (40, 200, 40), thick,
                          cv2.LINE_AA, shift=4)
        else:
            cv2.circle(canvas, tuple(_fixed(p.corners)[0, 0]), 16 * 2 * thick,
                       (230, 40, 40), -1 if id(p) in bound else width, cv2.LINE_AA, shift=4)
    for hp in result.hidden:
        pts = np.array(list(hp.points.values()))
        cv2.polylines(canvas, [_fixed(pts)], False, (230, 40, 230), width * 2, cv2.LINE_AA,
                      shift=4)
        for q in pts:
            cv2.circle(canvas, tuple(_fixed(q)[0, 0]), max(16, round(16 * hp.uncertainty)),
                       (230, 40, 230), width, cv2.LINE_AA, shift=4)
    for q in (truth or {}).values():
        x, y = np.round(q).astype(int)
        cv2.drawMarker(canvas, (int(x), int(y)), (255, 255, 255), cv2.MARKER_CROSS,
                       8 * width, width)
    for q in result.landmarks.values():
        cv2.circle(canvas, tuple(_fixed(q)[0, 0]), 16 * 3 * width, (250, 220, 0), -1,
                   cv2.LINE_AA, shift=4)
    side = np.full((h, panel, 3), 250, np.uint8)
    lines = [f"{result.type}" + (" (complete)" if result.complete else " (partial)"),
             f"cost {result.cost:.3f}" if np.isfinite(result.cost) else "no parse",
             f"turned {result.orientation:.0f} deg", ""]
    lines += [f"{role}: {p.kind}" for role, p in result.roles.items()] + [""]
    if result.configuration is not None:
        lines += _tree_lines(result.configuration, result.primitives)
    lines += [f"hidden: {hp.role}" for hp in result.hidden]
    scale = 0.42
    for k, text in enumerate(lines[: max(1, (h - 10) // 16)]):
        cv2.putText(side, text, (6, 18 + 16 * k), cv2.FONT_HERSHEY_SIMPLEX, scale,
                    (20, 20, 20), 1, cv2.LINE_AA)
    return np.hstack([canvas, side])


def _tree_lines(cfg, ps, depth: int = 0) -> list:
    terminals = not cfg.children or all(not c.children for c in cfg.children)
    roles = ", ".join(f"{r}={ps.primitives[i].kind}" for r, i in cfg.binding)
    out = ["  " * depth + cfg.symbol + (f": {roles}" if terminals else "")]
    if not terminals:
        for child in cfg.children:
            out += _tree_lines(child, ps, depth + 1)
    return out


def save_image(path, image) -> Path:
    """Write an RGB or grey uint8 image (PNG, JPEG, ... by the file's suffix).

    Returns
    -------
    Path
        The written file.
    """
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    img = np.asarray(image)
    if img.ndim == 3:
        img = cv2.cvtColor(img, cv2.COLOR_RGB2BGR)
    if not cv2.imwrite(str(p), img):
        raise BadImageError(f"{p}: cannot write an image of this type (try .png)")
    return p


def _fit(points, size, x0):
    pts = np.asarray(points, dtype=np.float64)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    scale = (size - 40) / max((hi - lo).max(), 1e-9)
    offset = (size - (hi - lo) * scale) / 2 + [x0, 0]
    return (pts - lo) * scale + offset


def _fixed(pts):
    return np.round(np.atleast_2d(pts) * 16).astype(np.int32).reshape(-1, 1, 2)


_CATEGORY_COLOURS = {"vertical": (230, 50, 50), "right": (40, 200, 40),
                     "left": (60, 110, 255), "horizontal": (240, 210, 0)}
_SIDE_COLOURS = {"upper": (255, 140, 0), "side_at_grasp": (0, 200, 200),
                 "lower": (230, 40, 230), "side_at_lowest": (140, 230, 60),
                 "fold": (170, 170, 170)}


_DIAGONAL_LAYER, _LAYER = (200, 200, 255), (255, 255, 200)


def _draw_arrangement(image, arrangement, corners, lower_half) -> None:
    """Draw the layers on the unfolded towel as bands parallel to its diagonal.

    The diagonal layer is the band along ``G`` -> ``L``; each half's layers follow it
    outward, the half named ``lower_half`` towards ``N2`` (the lower side's corner).
    Schematic: the order and the halves are the answer, not the bands' widths.
    """
    import shapely

    G, N1, L, N2 = corners
    towel = shapely.Polygon([G, N1, L, N2])
    axis = (L - G) / np.hypot(*(L - G))
    normal = np.array([-axis[1], axis[0]])  # points towards N2
    reach = abs(float((N2 - G) @ normal))
    upper_half = "right" if lower_half == "left" else "left"
    runs = {1.0: getattr(arrangement, lower_half), -1.0: getattr(arrangement, upper_half)}
    inner = 0.25 if any(runs.values()) else 1.0

    def band(a, b):  # the towel between signed distances a and b from the diagonal
        far = 2 * np.hypot(*(L - G))
        strip = shapely.Polygon([G - far * axis + a * normal, L + far * axis + a * normal,
                                 L + far * axis + b * normal, G - far * axis + b * normal])
        return towel.intersection(strip)

    bands = [(arrangement.diagonal, band(-inner * reach, inner * reach))]
    for sign, run in runs.items():
        edges = np.linspace(inner, 1.0, len(run) + 1) * reach * sign
        bands += [(k, band(edges[i], edges[i + 1])) for i, k in enumerate(run)]
    for k, shape in bands:
        if shape.is_empty or shape.geom_type != "Polygon":
            continue
        pts = np.asarray(shape.exterior.coords)
        colour = _DIAGONAL_LAYER if k == arrangement.diagonal else _LAYER
        cv2.fillPoly(image, [_fixed(pts)], colour, cv2.LINE_AA, shift=4)
        cv2.polylines(image, [_fixed(pts)], True, (160, 160, 160), 1, cv2.LINE_AA, shift=4)
        x, y = shape.representative_point().coords[0]
        label = f"L{k}" + ("m" if k in arrangement.mirrored else "")
        cv2.putText(image, label, (int(x) - 8, int(y) + 4), cv2.FONT_HERSHEY_SIMPLEX, 0.35,
                    (60, 60, 60), 1, cv2.LINE_AA)


def _draw_creases(image, explanation, corners, lower_on: str) -> None:
    """Draw a folding's creases on the unfolded-towel panel.

    The panel's corners are ``G, N1, L, N2`` (``N2`` the lower side's); the creases are
    :meth:`~.towel.synthesis.FoldExplanation.creases`. The folding's rectangle
    ``G, A, L, B`` is mapped affinely onto the panel: ``A`` is ``N2`` when it lies on
    the image side ``lower_on`` of the diagonal.
    """
    G, A, L, _ = explanation.rectangle
    axis, off = L - G, A - G
    a_on = "left" if axis[0] * off[1] - axis[1] * off[0] > 0 else "right"
    Gp, N1, _, N2 = corners
    to = np.stack([N2 if a_on == lower_on else N1, N1 if a_on == lower_on else N2]) - Gp
    M = to.T @ np.linalg.inv(np.stack([A - G, explanation.rectangle[3] - G]).T)
    for crease in explanation.creases():
        p, q = ((x - G) @ M.T + Gp for x in crease)
        cv2.line(image, tuple(np.round(p).astype(int)), tuple(np.round(q).astype(int)),
                 (40, 40, 40), 2, cv2.LINE_AA)


def draw_towel(depth, analysis, *, panel: int = 260):
    """Draw a hanging-towel analysis: edges, layers, sides, corners and the unfolded towel.

    Parameters
    ----------
    depth : ndarray of shape (H, W)
        The depth image (millimetres or metres), or None to draw on black.
    analysis : garment_perception.towel.TowelAnalysis
    panel : int
        Width in pixels of the unfolded-towel panel.

    Returns
    -------
    ndarray of shape (H, 2 W + panel, 3), uint8
        Left: the depth with the edges by direction category (vertical red, right-
        inclined green, left-inclined blue, horizontal yellow), junctions white and the
        layers filled. Middle: the edges by towel side in the best configuration (folds
        grey), the grasp point (white ring), the lowest point, candidate corners (small
        rings) and the first grasp proposal (large cross). Right: the unfolded towel,
        its sides coloured the same way, the layers laid out on it (the best
        arrangement: the diagonal layer along the diagonal, the others outward on their
        halves, ``m`` for mirrored; layer ``Lk`` is the one so labelled on the left),
        with the grasp corner, the lowest corner and the corner the first proposal
        leads to, and, where a folding of the unfolded towel shows the edges seen, its
        creases (dark lines).
    """
    from garment_perception.live.loop import colourise_depth

    topo = analysis.topology
    g = topo.graph
    if depth is None:
        w, h = g.image_size or (640, 480)
        base = np.zeros((h, w, 3), np.uint8)
    else:
        base = colourise_depth(depth) // 2
    h = base.shape[0]
    width = max(1, round(max(base.shape[:2]) / 320))
    left, middle = base.copy(), base.copy()
    fill = left.copy()
    for k, layer in enumerate(topo.layers):
        colour = _DIAGONAL_LAYER if k == topo.diagonal else _LAYER
        cv2.fillPoly(fill, [_fixed(layer.polygon(g))], colour, cv2.LINE_AA, shift=4)
    left = cv2.addWeighted(left, 0.6, fill, 0.4, 0)
    for k, layer in enumerate(topo.layers):
        x, y = layer.polygon(g).mean(axis=0)
        cv2.putText(left, f"L{k}", (int(x) - 8, int(y) + 4), cv2.FONT_HERSHEY_SIMPLEX,
                    0.35 * width, (255, 255, 255), 1, cv2.LINE_AA)
    sides = analysis.edge_sides
    for e in g.edges:
        cv2.polylines(left, [_fixed(e.polyline)], False, _CATEGORY_COLOURS[e.category()],
                      width, cv2.LINE_AA, shift=4)
        side = sides.get(e.id)
        cv2.polylines(middle, [_fixed(e.polyline)], False,
                      _SIDE_COLOURS.get(side, (90, 90, 90)), width * (3 if side else 1),
                      cv2.LINE_AA, shift=4)
    for j in g.junctions:
        cv2.circle(left, tuple(_fixed(j.xy)[0, 0]), 16 * 2 * width, (255, 255, 255), -1,
                   cv2.LINE_AA, shift=4)
    for c in analysis.corners:
        r = 16 * (6 if c.name in ("grasp", "lowest") else 3) * width
        cv2.circle(middle, tuple(_fixed(c.pixel)[0, 0]), r, (255, 255, 255), width,
                   cv2.LINE_AA, shift=4)
    if analysis.proposals:
        x, y = np.round(analysis.proposals[0].pixel).astype(int)
        cv2.drawMarker(middle, (int(x), int(y)), (255, 255, 0), cv2.MARKER_CROSS,
                       14 * width, 2 * width)
    lines = [f"layers: {len(topo.layers)}", f"configurations: {len(topo.configurations)}",
             f"ties: {topo.ties} (arrangements: {topo.arrangement_ties})",
             f"lower side on the image {topo.best.lower_on}"]
    if topo.fold_models:  # the creases drawn are the first tied folding's
        lines.append(f"folded {len(topo.fold_models[0].folds)} times (creases dark; "
                     f"{len(topo.fold_models)} tied)")
    lines.append("")
    for i, p in enumerate(analysis.proposals[:3]):
        lines.append(f"{i + 1}. {p.kind} at ({p.pixel[0]:.0f}, {p.pixel[1]:.0f})")
        if i == 0:  # the first proposal's motion in full, the panel's width a line
            lines += ["   " + t for t in textwrap.wrap(p.action, 38)]
    lines += [t for w in analysis.warnings for t in textwrap.wrap("warning: " + w, 40)]
    # the unfolded towel: G top left, L bottom right; the lower side's half below; then
    # the text, the images padded below when it runs longer than they are tall
    m, s = 30, panel - 60
    text_top = int(m + 0.7 * s) + 50
    rows = max(h, text_top + 16 * len(lines))
    left, middle = (np.pad(a, ((0, rows - h), (0, 0), (0, 0))) for a in (left, middle))
    side_panel = np.full((rows, panel, 3), 250, np.uint8)
    G, N1, L, N2 = (np.array(p, float) for p in
                    ([m, m], [m + s, m], [m + s, m + 0.7 * s], [m, m + 0.7 * s]))
    if topo.arrangements:
        lower_half = topo.best.lower_on if topo.configurations else "left"
        _draw_arrangement(side_panel, topo.arrangements[0], (G, N1, L, N2), lower_half)
    if topo.fold_models and topo.configurations:
        _draw_creases(side_panel, topo.fold_models[0], (G, N1, L, N2), topo.best.lower_on)
    for (a, b), name in (((G, N1), "upper"), ((N1, L), "side_at_lowest"),
                         ((L, N2), "lower"), ((N2, G), "side_at_grasp")):
        seen = name in sides.values()
        cv2.line(side_panel, tuple(a.astype(int)), tuple(b.astype(int)),
                 _SIDE_COLOURS[name] if seen else (210, 210, 210), 4 if seen else 1,
                 cv2.LINE_AA)
    cv2.line(side_panel, tuple(G.astype(int)), tuple(L.astype(int)), (120, 120, 120), 1,
             cv2.LINE_AA)
    target = analysis.proposals[0].target if analysis.proposals else ""
    for p, label in ((G, "G held"), (L, "L lowest"), (N1, "N1"), (N2, "N2")):
        hit = (label == "N2" and "lower" in target) or \
            (label == "N1" and "side_at_lowest" in target)
        cv2.circle(side_panel, tuple(p.astype(int)), 7 if hit else 4,
                   (200, 0, 0) if hit else (60, 60, 60), -1, cv2.LINE_AA)
        (tw, _), _ = cv2.getTextSize(label, cv2.FONT_HERSHEY_SIMPLEX, 0.4, 1)
        x = int(p[0]) - 12 if p[0] < panel / 2 else int(p[0]) + 12 - tw  # inside the panel
        cv2.putText(side_panel, label, (x, int(p[1]) + (-10 if p[1] < 60 else 22)),
                    cv2.FONT_HERSHEY_SIMPLEX, 0.4, (30, 30, 30), 1, cv2.LINE_AA)
    for i, text in enumerate(lines):
        cv2.putText(side_panel, text, (8, text_top + 16 * i),
                    cv2.FONT_HERSHEY_SIMPLEX, 0.38, (30, 30, 30), 1, cv2.LINE_AA)
    return np.hstack([left, middle, side_panel])
