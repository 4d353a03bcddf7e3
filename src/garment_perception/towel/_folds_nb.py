"""Compiled kernels of the folding search: convex layers cut, hidden and compared.

Private: inputs are contiguous float64 arrays already checked by
:mod:`garment_perception.towel.synthesis`. Every layer of a folded rectangle is a
convex polygon (a rectangle cut by lines and turned over stays convex), which is what
makes these kernels short: a line meets a convex polygon, or the band ``tolerance``
wide around one, in a single interval. And every way a folding's flaps went stacks the
same layers in another order, so where each layer hides another is worked out once per
folding and each order is told by the layers' names.
"""

import numpy as np
from numba import njit

__all__ = [
    "agreement_kernel",
    "border_share_kernel",
    "clipped_areas_kernel",
    "first_near_layer_kernel",
    "flap_orders_agreement_kernel",
    "flap_orders_kernel",
    "fold_stack_kernel",
    "hidden_stretches_kernel",
    "labelled_stretches_kernel",
    "layer_shadows_kernel",
    "near_distances_kernel",
    "nearest_segments_kernel",
    "overlap_rows_kernel",
    "row_crossings_kernel",
    "shoelace_kernel",
    "shown_agreement_kernel",
    "split_convex_kernel",
]


@njit(cache=True)
def shoelace_kernel(corners):
    """Return twice the signed area of a polygon's corners (K, 2).

    Positive for corners anticlockwise with y up (the shoelace formula). O(K).
    """
    k = corners.shape[0]
    twice = 0.0
    for i in range(k):
        u = corners[i]
        v = corners[(i + 1) % k]
        twice += u[0] * v[1] - v[0] * u[1]
    return twice


@njit(cache=True)
def split_convex_kernel(corners, point, normal):
    """Cut a convex polygon by a line into the parts on its two sides.

    ``corners`` (K, 2) in order (either way round, not closed); the line holds ``point``
    and has ``normal``. Returns ``(plus, minus)``: the corners of the part with
    ``normal . (x - point) >= 0`` and of the other part, each (M, 2), possibly empty.
    O(K) (Sutherland-Hodgman against one half-plane).
    """
    k = corners.shape[0]
    side = np.empty(k)
    for i in range(k):
        s = normal[0] * (corners[i, 0] - point[0]) + normal[1] * (corners[i, 1] - point[1])
        # a corner within rounding of the line lies on it: a fold along a crease laid
        # before would otherwise cross the crease's rounding back and forth
        side[i] = 0.0 if abs(s) < 1e-9 else s
    plus = np.empty((2 * k, 2))
    minus = np.empty((2 * k, 2))
    n_plus = 0
    n_minus = 0
    for i in range(k):
        a = corners[i]
        b = corners[(i + 1) % k]
        sa, sb = side[i], side[(i + 1) % k]
        if sa >= 0.0:
            plus[n_plus] = a
            n_plus += 1
        if sa <= 0.0:
            minus[n_minus] = a
            n_minus += 1
        if (sa > 0.0 > sb) or (sa < 0.0 < sb):  # the edge crosses the line
            t = sa / (sa - sb)
            x = a[0] + t * (b[0] - a[0])
            y = a[1] + t * (b[1] - a[1])
            plus[n_plus, 0] = x
            plus[n_plus, 1] = y
            minus[n_minus, 0] = x
            minus[n_minus, 1] = y
            n_plus += 1
            n_minus += 1
    return plus[:n_plus].copy(), minus[:n_minus].copy()


@njit(cache=True)
def fold_stack_kernel(xy, starts, maps, ids, point, direction, keep, to_front, min_area):
    """Fold a stack of convex layers along a line, the side holding ``keep`` staying.

    The stack is ``xy`` (V, 2) with layer ``k`` at ``xy[starts[k]:starts[k + 1]]``, its
    affine map ``maps[k]`` (3, 3) and its name ``ids[k]``; ``direction`` is a unit
    vector. Every layer is cut by the line; the parts on ``keep``'s side stay, the
    others are turned over (reflected across the line, their order reversed) and laid
    in front of the rest or behind it; parts of at most ``min_area`` are dropped. A
    part of layer ``k`` is named ``2 ids[k]`` if it stays, ``2 ids[k] + 1`` if turned
    over (so its name says which side of each fold it came from). Returns the folded
    ``(xy, starts, maps, ids)``, or empty arrays if the line leaves either side empty.
    O(V).
    """
    n = starts.shape[0] - 1
    normal = np.array([-direction[1], direction[0]])  # unit
    if normal[0] * (keep[0] - point[0]) + normal[1] * (keep[1] - point[1]) < 0.0:
        normal = -normal
    # the reflection across the line: x -> M x + t
    u, v = direction[0], direction[1]
    m00, m01, m11 = 2 * u * u - 1, 2 * u * v, 2 * v * v - 1
    t0 = point[0] - m00 * point[0] - m01 * point[1]
    t1 = point[1] - m01 * point[0] - m11 * point[1]
    R = np.array([[m00, m01, t0], [m01, m11, t1], [0.0, 0.0, 1.0]])
    # each layer cut once: its parts kept in two stacks of their own, each part at most
    # twice its layer's corners
    part_xy = (np.empty((2 * xy.shape[0], 2)), np.empty((2 * xy.shape[0], 2)))
    part_starts = (np.zeros(n + 1, dtype=np.int64), np.zeros(n + 1, dtype=np.int64))
    part_layer = (np.empty(n, dtype=np.int64), np.empty(n, dtype=np.int64))
    count = np.zeros(2, dtype=np.int64)
    for k in range(n):
        parts = split_convex_kernel(xy[starts[k]:starts[k + 1]], point, normal)
        for which in range(2):  # 0: the part that stays, 1: the flap's
            part = parts[which]
            m = part.shape[0]
            if m < 3 or 0.5 * abs(shoelace_kernel(part)) <= min_area:
                continue
            c, at = count[which], part_starts[which][count[which]]
            part_xy[which][at:at + m] = part
            part_layer[which][c] = k
            part_starts[which][c + 1] = at + m
            count[which] += 1
    if count[0] == 0 or count[1] == 0:
        return (np.zeros((0, 2)), np.zeros(1, dtype=np.int64), np.zeros((0, 3, 3)),
                np.zeros(0, dtype=np.int64))
    total = count[0] + count[1]
    out_xy = np.empty((part_starts[0][count[0]] + part_starts[1][count[1]], 2))
    out_starts = np.zeros(total + 1, dtype=np.int64)
    out_maps = np.empty((total, 3, 3))
    out_ids = np.empty(total, dtype=np.int64)
    used = 0
    # the flap first when it goes in front: the stay's parts front to back, the flap's
    # back to front (turned over, their order reverses)
    for half in range(2):
        flap = (half == 0) == to_front
        which = 1 if flap else 0
        for r in range(count[which]):
            q = count[which] - 1 - r if flap else r
            s0, s1 = part_starts[which][q], part_starts[which][q + 1]
            k = part_layer[which][q]
            for j in range(s1 - s0):
                x, y = part_xy[which][s0 + j, 0], part_xy[which][s0 + j, 1]
                if flap:
                    out_xy[used + j, 0] = m00 * x + m01 * y + t0
                    out_xy[used + j, 1] = m01 * x + m11 * y + t1
                else:
                    out_xy[used + j, 0] = x
                    out_xy[used + j, 1] = y
            slot = (0 if half == 0 else count[1 - which]) + r
            out_maps[slot] = R @ maps[k] if flap else maps[k]
            out_ids[slot] = 2 * ids[k] + which
            used += s1 - s0
            out_starts[slot + 1] = used
    return out_xy, out_starts, out_maps, out_ids


@njit(cache=True)
def flap_orders_kernel(first_ids, ids, n_folds):
    """Return how the layers stack for every way the flaps of ``n_folds`` folds went.

    ``first_ids``: the layers' names before the folds, front to back; ``ids``: the
    names of the layers once folded with every flap in front (:func:`fold_stack_kernel`).
    The layers are the same whichever way the flaps went (each is cut the same), and
    only their order changes: a fold keeps the staying parts in order and lays the
    turned ones, reversed, in front or behind. Returns ``(2^n_folds, P)``: row ``m``
    lists, front to back, the indices into ``ids`` of the layers when fold ``i`` laid
    its flap in front unless bit ``n_folds - 1 - i`` of ``m`` is set (the order of
    ``itertools.product((True, False), repeat=n_folds)``). O(2^f f P).
    """
    n = ids.shape[0]
    out = np.empty((1 << n_folds, n), dtype=np.int64)
    stack = np.empty(n + first_ids.shape[0], dtype=np.int64)
    stay = np.empty_like(stack)
    flap = np.empty_like(stack)
    for m in range(1 << n_folds):
        size = first_ids.shape[0]
        stack[:size] = first_ids
        for i in range(n_folds):
            shift = n_folds - 1 - i  # the folds still to come after this one
            n_stay = n_flap = 0
            for r in range(size):
                for which in range(2):
                    part = 2 * stack[r] + which
                    kept = False  # a part is there if some layer at the end descends from it
                    for c in range(n):
                        if ids[c] >> shift == part:
                            kept = True
                            break
                    if kept and which == 0:
                        stay[n_stay] = part
                        n_stay += 1
                    elif kept:
                        flap[n_flap] = part
                        n_flap += 1
            front = (m >> shift) & 1 == 0
            size = 0
            for half in range(2):
                if (half == 0) == front:
                    for r in range(n_flap):
                        stack[size] = flap[n_flap - 1 - r]
                        size += 1
                else:
                    for r in range(n_stay):
                        stack[size] = stay[r]
                        size += 1
        for r in range(size):
            for c in range(n):
                if ids[c] == stack[r]:
                    out[m, r] = c
    return out


@njit(cache=True)
def flap_orders_agreement_kernel(xy, starts, orders, shadows, seen_points, seen_a, seen_b,
                                 tolerance, step, at_least):
    """Return :func:`shown_agreement_kernel` of each stacking order and of its reverse.

    ``orders`` (n, P) as :func:`flap_orders_kernel` gives them. Returns ``(scores,
    residuals)``, each (n, 2): column 1 for the stack seen from its back (the order
    reversed). O(n (P^3 V + m s + n r)).
    """
    scores = np.empty((orders.shape[0], 2))
    residuals = np.empty((orders.shape[0], 2))
    for m in range(orders.shape[0]):
        for turned in range(2):
            order = orders[m, ::-1].copy() if turned else orders[m].copy()
            scores[m, turned], residuals[m, turned] = shown_agreement_kernel(
                xy, starts, order, shadows, seen_points, seen_a, seen_b, tolerance, step,
                at_least)
    return scores, residuals


@njit(cache=True)
def _clip(lo, hi, p, q):
    """Narrow ``[lo, hi]`` to the t with ``p + q t >= 0``."""
    if q > 0.0:
        lo = max(lo, -p / q)
    elif q < 0.0:
        hi = min(hi, -p / q)
    elif p < 0.0:
        hi = -1.0
    return lo, hi


@njit(cache=True)
def _near_interval(a, b, xy, start, stop, turn, tolerance):
    """Return the ``t`` in [0, 1] where ``a + t (b - a)`` lies near a convex polygon.

    Near: within ``tolerance``; the polygon is ``xy[start:stop]``, its corners
    anticlockwise (y up) when ``turn`` is 1, clockwise when -1. The band around it
    is the polygon itself, a rectangle along each side and a disk at each corner; each
    meets the line in an interval and, the band being convex, their hull is where it
    meets the band.
    Returns ``(lo, hi)``, ``lo > hi`` when empty. O(K) for K corners.
    """
    dx = b[0] - a[0]
    dy = b[1] - a[1]
    k = stop - start
    best_lo, best_hi = 2.0, -1.0
    lo, hi = 0.0, 1.0  # inside the polygon: on the inner side of every side's line
    for i in range(k):
        u = xy[start + i]
        v = xy[start + (i + 1) % k]
        ex, ey = v[0] - u[0], v[1] - u[1]
        lo, hi = _clip(lo, hi, turn * (ex * (a[1] - u[1]) - ey * (a[0] - u[0])),
                       turn * (ex * dy - ey * dx))
    if lo <= hi:
        best_lo, best_hi = lo, hi
    for i in range(k):
        u = xy[start + i]
        v = xy[start + (i + 1) % k]
        ex, ey = v[0] - u[0], v[1] - u[1]
        length = np.hypot(ex, ey)
        if length > 0.0:  # the rectangle along the side
            wx, wy = ex / length, ey / length
            along = wx * (a[0] - u[0]) + wy * (a[1] - u[1])
            rate = wx * dx + wy * dy
            off = wx * (a[1] - u[1]) - wy * (a[0] - u[0])
            off_rate = wx * dy - wy * dx
            lo, hi = 0.0, 1.0
            lo, hi = _clip(lo, hi, along, rate)
            lo, hi = _clip(lo, hi, length - along, -rate)
            lo, hi = _clip(lo, hi, tolerance - off, -off_rate)
            lo, hi = _clip(lo, hi, tolerance + off, off_rate)
            if lo <= hi:
                best_lo, best_hi = min(best_lo, lo), max(best_hi, hi)
        # the disk at the corner: |a - u + t d|^2 <= tolerance^2
        fx, fy = a[0] - u[0], a[1] - u[1]
        qa = dx * dx + dy * dy
        qb = fx * dx + fy * dy
        qc = fx * fx + fy * fy - tolerance * tolerance
        if qa > 0.0:
            disc = qb * qb - qa * qc
            if disc >= 0.0:
                root = np.sqrt(disc)
                lo, hi = max(0.0, (-qb - root) / qa), min(1.0, (-qb + root) / qa)
                if lo <= hi:
                    best_lo, best_hi = min(best_lo, lo), max(best_hi, hi)
    return best_lo, best_hi


@njit(cache=True)
def layer_shadows_kernel(xy, starts, tolerance):
    """Return where each layer comes within ``tolerance`` of each other layer's sides.

    ``xy`` (V, 2): the layers' corners one after the other, layer ``k`` being
    ``xy[starts[k]:starts[k + 1]]``, each a convex polygon; the side starting at
    corner ``i`` runs to the layer's next corner. Returns ``(V, P, 2)``: for side ``i``
    and layer ``j``, the interval ``[lo, hi]`` of ``t`` in [0, 1] where the side lies
    within ``tolerance`` of layer ``j`` (``lo > hi`` when it does not, and for the
    side's own layer). In whatever order the layers are stacked, a side is hidden
    where a layer in front of it comes near: the flap orders of one folding share
    these. O((P V)^2) for P layers of V corners.
    """
    n_layers = starts.shape[0] - 1
    out = np.empty((xy.shape[0], n_layers, 2))
    out[:, :, 0] = 2.0
    out[:, :, 1] = -1.0
    turn = np.empty(n_layers)
    for k in range(n_layers):
        turn[k] = 1.0 if shoelace_kernel(xy[starts[k]:starts[k + 1]]) >= 0.0 else -1.0
    for k in range(n_layers):
        s, e = starts[k], starts[k + 1]
        for i in range(s, e):
            a = xy[i]
            b = xy[s + (i - s + 1) % (e - s)]
            for j in range(n_layers):
                if j != k:
                    out[i, j, 0], out[i, j, 1] = _near_interval(
                        a, b, xy, starts[j], starts[j + 1], turn[j], tolerance)
    return out


@njit(cache=True)
def hidden_stretches_kernel(xy, starts, order, shadows, min_length):
    """Return the stretches of the layers' sides that no layer in front comes near.

    The layers are ``xy`` and ``starts`` as in :func:`layer_shadows_kernel`, stacked
    front to back as ``order`` lists them (indices of layers), with their
    ``shadows``. Returns ``(side, t0, t1)``: for each visible stretch, the side it
    lies on (its first corner's index in ``xy``) and where it starts and ends along
    it (0 to 1), front layers first; stretches shorter than ``min_length`` (and sides
    shorter than 1e-6) are left out. O(P^3 V) at worst for P layers of V corners (each
    side's intervals insertion-sorted; a few layers).
    """
    n_layers = order.shape[0]
    # a side with m layers in front shows in at most m + 1 stretches
    side = np.empty(xy.shape[0] * max(n_layers, 1), dtype=np.int64)
    t0 = np.empty(side.shape[0])
    t1 = np.empty(side.shape[0])
    lo = np.empty(n_layers)
    hi = np.empty(n_layers)
    n_out = 0
    for r in range(n_layers):
        k = order[r]
        s, e = starts[k], starts[k + 1]
        for i in range(s, e):
            b = s + (i - s + 1) % (e - s)
            length = np.hypot(xy[b, 0] - xy[i, 0], xy[b, 1] - xy[i, 1])
            if length < 1e-6:
                continue
            m = 0
            for f in range(r):  # the layers in front, by where they start hiding it
                x, y = shadows[i, order[f], 0], shadows[i, order[f], 1]
                if x <= y:
                    q = m  # insertion sort: a few layers
                    while q > 0 and lo[q - 1] > x:
                        lo[q], hi[q] = lo[q - 1], hi[q - 1]
                        q -= 1
                    lo[q], hi[q] = x, y
                    m += 1
            at = 0.0
            for q in range(m + 1):  # sweep the hidden intervals left to right
                nxt = 1.0 if q == m else lo[q]
                if (nxt - at) * length > min_length:
                    side[n_out], t0[n_out], t1[n_out] = i, at, nxt
                    n_out += 1
                if q < m:
                    at = max(at, hi[q])
    return side[:n_out].copy(), t0[:n_out].copy(), t1[:n_out].copy()


@njit(cache=True)
def _stretch_ends(xy, starts, side, t0, t1):
    """Return the ends of stretches of layer sides (:func:`hidden_stretches_kernel`).

    As ``(p, q, layer, after)``: each stretch's first and last point, the layer it is
    a side of and the index of the side's second corner. O(n log P).
    """
    n = side.shape[0]
    p = np.empty((n, 2))
    q = np.empty((n, 2))
    layer = np.empty(n, dtype=np.int64)
    after = np.empty(n, dtype=np.int64)
    for i in range(n):
        k = np.searchsorted(starts, side[i], side="right") - 1
        layer[i] = k
        after[i] = side[i] + 1 if side[i] + 1 < starts[k + 1] else starts[k]
        for c in range(2):
            d = xy[after[i], c] - xy[side[i], c]
            p[i, c] = xy[side[i], c] + t0[i] * d
            q[i, c] = xy[side[i], c] + t1[i] * d
    return p, q, layer, after


@njit(cache=True)
def labelled_stretches_kernel(xy, starts, maps, rectangle, hide, on_side):
    """Return the visible stretches of a stack's borders, their ends and their sides.

    The stack is ``xy`` and ``starts`` front to back (:func:`layer_shadows_kernel`;
    sides within ``hide`` of a layer in front hidden), ``maps`` (P, 3, 3) each layer's
    map from the unfolded towel, ``rectangle`` (4, 2) the unfolded towel. Each stretch
    is labelled with the rectangle's side (0 to 3) that its side, mapped back, lies
    along within ``on_side`` at both ends, or -1 (a fold). Returns ``(p, q, labels)``.
    O((P V)^2).
    """
    n_layers = starts.shape[0] - 1
    side, t0, t1 = hidden_stretches_kernel(xy, starts, np.arange(n_layers),
                                           layer_shadows_kernel(xy, starts, hide), 1e-3)
    p, q, layer, after = _stretch_ends(xy, starts, side, t0, t1)
    labels = np.full(side.shape[0], -1, dtype=np.int64)
    back = np.empty((n_layers, 3, 3))
    for k in range(n_layers):
        back[k] = np.linalg.inv(maps[k])
    ends = np.empty((2, 2))
    flat = np.empty((2, 2))
    for i in range(side.shape[0]):
        k = layer[i]
        ends[0], ends[1] = xy[side[i]], xy[after[i]]
        for e in range(2):
            for c in range(2):
                flat[e, c] = back[k, c, 0] * ends[e, 0] + back[k, c, 1] * ends[e, 1] \
                    + back[k, c, 2]
        for r in range(4):
            u, v = rectangle[r], rectangle[(r + 1) % 4]
            length = max(np.hypot(v[0] - u[0], v[1] - u[1]), 1e-12)
            tx, ty = (v[0] - u[0]) / length, (v[1] - u[1]) / length
            off = 0.0
            for e in range(2):
                off = max(off, abs(tx * (flat[e, 1] - u[1]) - ty * (flat[e, 0] - u[0])))
            if off <= on_side:
                labels[i] = r
                break
    return p, q, labels


@njit(cache=True)
def first_near_layer_kernel(point, xy, starts, distance):
    """Return the first layer holding ``point`` or within ``distance`` of it, or -1.

    The layers are ``xy`` and ``starts`` (:func:`layer_shadows_kernel`), each convex.
    O(V).
    """
    for k in range(starts.shape[0] - 1):
        s, e = starts[k], starts[k + 1]
        lo, hi, near = np.inf, -np.inf, np.inf
        for i in range(s, e):
            a = xy[i]
            b = xy[s + (i - s + 1) % (e - s)]
            cross = (b[0] - a[0]) * (point[1] - a[1]) - (b[1] - a[1]) * (point[0] - a[0])
            lo, hi = min(lo, cross), max(hi, cross)
            near = min(near, _segment_distance(point[0], point[1], a, b))
        if lo >= 0.0 or hi <= 0.0 or near <= distance:
            return k
    return -1


@njit(cache=True)
def clipped_areas_kernel(xy, starts, clip_xy, clip_starts):
    """Return the area of each polygon inside each convex polygon, (n, m).

    Polygons ``xy[starts[i]:starts[i + 1]]`` (simple, either way round) clipped by the
    convex ``clip_xy[clip_starts[j]:clip_starts[j + 1]]`` one half-plane after another
    (Sutherland-Hodgman: on a concave polygon the result may run back along itself,
    which adds no area). O(n m K^2) for K corners.
    """
    n, m = starts.shape[0] - 1, clip_starts.shape[0] - 1
    out = np.zeros((n, m))
    for i in range(n):
        for j in range(m):
            part = xy[starts[i]:starts[i + 1]].copy()
            c0, c1 = clip_starts[j], clip_starts[j + 1]
            turn = 1.0 if shoelace_kernel(clip_xy[c0:c1]) >= 0.0 else -1.0
            for r in range(c0, c1):
                u = clip_xy[r]
                v = clip_xy[c0 + (r - c0 + 1) % (c1 - c0)]
                if part.shape[0] == 0:
                    break
                # the inner side of the edge u -> v: left of it when anticlockwise
                normal = np.array([-(v[1] - u[1]) * turn, (v[0] - u[0]) * turn])
                part = split_convex_kernel(part, u, normal)[0]
            if part.shape[0] >= 3:
                out[i, j] = 0.5 * abs(shoelace_kernel(part))
    return out


@njit(cache=True)
def nearest_segments_kernel(points, a, b):
    """Return each point's distance from the nearest segment ``a[i]-b[i]`` and its index.

    The first of equally near segments; ``(inf, -1)`` with no segments. O(m n) for m
    points and n segments.
    """
    dist = np.full(points.shape[0], np.inf)
    index = np.full(points.shape[0], -1, dtype=np.int64)
    for p in range(points.shape[0]):
        for i in range(a.shape[0]):
            d = _segment_distance(points[p, 0], points[p, 1], a[i], b[i])
            if d < dist[p]:
                dist[p], index[p] = d, i
    return dist, index


@njit(cache=True)
def _segment_distance(x, y, a, b):
    dx, dy = b[0] - a[0], b[1] - a[1]
    fx, fy = x - a[0], y - a[1]
    q = dx * dx + dy * dy
    t = 0.0 if q == 0.0 else min(1.0, max(0.0, (fx * dx + fy * dy) / q))
    return np.hypot(fx - t * dx, fy - t * dy)


@njit(cache=True)
def near_distances_kernel(points, a, b, tolerance):
    """Return each point's distance from the nearest segment ``a[i]-b[i]``, if near.

    Near: within ``tolerance``. Points farther from every segment get a value above it (the
    segments whose bounding box lies farther away are skipped, so the distance is not
    known there). O(m n) for m points and n segments.
    """
    return _near_distances_while(points, a, b, tolerance, 1.0, -np.inf)[0]


@njit(cache=True)
def agreement_kernel(shown_points, shown_a, shown_b, seen_points, seen_a, seen_b, tolerance):
    """Return how well two sets of segments cover each other, and the largest gap.

    Each set is given by points sampled along it and by its segments ``a[i]-b[i]``.
    The score is the harmonic mean of the shares of each set's points within
    ``tolerance`` of the other set's segments (0 if either share is 0); the gap is
    the largest distance of a point from the other set, at most ``tolerance``.
    O(m s + n r) for m and n points and r and s segments.
    """
    gap = 0.0
    shares = np.zeros(2)
    for which in range(2):
        if which == 0:
            d = near_distances_kernel(shown_points, seen_a, seen_b, tolerance)
        else:
            d = near_distances_kernel(seen_points, shown_a, shown_b, tolerance)
        if d.shape[0] == 0:
            continue
        shares[which] = np.mean(d <= tolerance)
        gap = max(gap, d.max())
    return _harmonic(shares[0], shares[1]), min(gap, tolerance)


@njit(cache=True)
def _harmonic(x, y):
    """Return the harmonic mean of two shares, 0 if either is 0."""
    return 0.0 if min(x, y) == 0.0 else 2.0 * x * y / (x + y)


@njit(cache=True)
def _near_distances_while(points, a, b, tolerance, other, at_least):
    """:func:`near_distances_kernel`, stopped once the points near cannot be enough.

    Enough: the harmonic mean of their share and ``other`` (the other set's share,
    or an upper bound of it) still able to reach ``at_least``. The points are taken in
    eight interleaved passes, so that a short share shows early. Returns
    ``(distances, True)``, or ``(partial distances, False)`` once stopped.
    O(m n) for m points and n segments.
    """
    n, m = a.shape[0], points.shape[0]
    lo_x = np.minimum(a[:, 0], b[:, 0]) - tolerance
    hi_x = np.maximum(a[:, 0], b[:, 0]) + tolerance
    lo_y = np.minimum(a[:, 1], b[:, 1]) - tolerance
    hi_y = np.maximum(a[:, 1], b[:, 1]) + tolerance
    out = np.full(m, 2.0 * tolerance + 1.0)
    misses = 0
    for first in range(8):
        for p in range(first, m, 8):
            x, y = points[p, 0], points[p, 1]
            best = out[p]
            for i in range(n):
                if x < lo_x[i] or x > hi_x[i] or y < lo_y[i] or y > hi_y[i]:
                    continue
                best = min(best, _segment_distance(x, y, a[i], b[i]))
            out[p] = best
            if best > tolerance:
                misses += 1
                if _harmonic((m - misses) / m, other) < at_least:
                    return out, False
    return out, True


@njit(cache=True)
def shown_agreement_kernel(xy, starts, order, shadows, seen_points, seen_a, seen_b,
                           tolerance, step, at_least):
    """Return :func:`agreement_kernel` of a stack's visible borders and the edges seen.

    The stack is ``xy``, ``starts``, ``order`` and ``shadows`` as in
    :func:`hidden_stretches_kernel`; its visible stretches are sampled every ``step``
    (ends included, as the edges seen were). ``(0, tolerance)`` when nothing shows;
    ``(-1, tolerance)`` as soon as the agreement is sure to fall short of ``at_least``
    (the points near the other set are counted as they come: most stacks of a search
    are told so after a few of them). O(P^3 V + m s + n r).
    """
    side, t0, t1 = hidden_stretches_kernel(xy, starts, order, shadows, 1e-3)
    n = side.shape[0]
    if n == 0 or seen_points.shape[0] == 0:
        return 0.0, tolerance
    a, b, _, _ = _stretch_ends(xy, starts, side, t0, t1)
    count = np.empty(n, dtype=np.int64)
    for i in range(n):
        count[i] = max(int(np.ceil(np.hypot(b[i, 0] - a[i, 0], b[i, 1] - a[i, 1]) / step)), 1)
    # the edges seen first: of the two shares, theirs falls short most often
    near_seen, whole = _near_distances_while(seen_points, a, b, tolerance, 1.0, at_least)
    if not whole:
        return -1.0, tolerance
    seen_share = np.mean(near_seen <= tolerance)
    points = np.empty((int(count.sum() + n), 2))
    at = 0
    for i in range(n):
        for k in range(count[i] + 1):
            t = k / count[i]
            points[at, 0] = a[i, 0] + t * (b[i, 0] - a[i, 0])
            points[at, 1] = a[i, 1] + t * (b[i, 1] - a[i, 1])
            at += 1
    near_shown, whole = _near_distances_while(points, seen_a, seen_b, tolerance, seen_share,
                                              at_least)
    if not whole:
        return -1.0, tolerance
    return _harmonic(np.mean(near_shown <= tolerance), seen_share), \
        min(max(near_shown.max(), near_seen.max()), tolerance)


@njit(cache=True)
def row_crossings_kernel(xy, ring_starts, first_row, n_rows):
    """Where each pixel row's centre line crosses a polygon's rings, sorted along it.

    Row ``r`` is the line ``y = first_row + r + 0.5``; the rings are
    ``xy[ring_starts[i]:ring_starts[i + 1]]`` (not closed). Returns ``(xs, offsets)``:
    row ``r``'s crossings are ``xs[offsets[r]:offsets[r + 1]]``, so that pairs of them
    bound the polygon's inside (even-odd). O(E n_rows) for E sides.
    """
    counts = np.zeros(n_rows, dtype=np.int64)
    for filling in (False, True):
        if filling:
            offsets = np.zeros(n_rows + 1, dtype=np.int64)
            offsets[1:] = np.cumsum(counts)
            xs = np.empty(offsets[-1])
            fill = offsets[:n_rows].copy()
        else:  # the first pass counts the crossings
            offsets = np.zeros(1, dtype=np.int64)
            xs = np.empty(0)
            fill = np.zeros(1, dtype=np.int64)
        for i in range(ring_starts.shape[0] - 1):
            s, e = ring_starts[i], ring_starts[i + 1]
            for j in range(s, e):
                a = xy[j]
                b = xy[s + (j - s + 1) % (e - s)]
                # the rows whose centre lies in [low y, high y) of the side
                r_lo = max(int(np.ceil(min(a[1], b[1]) - 0.5)) - first_row, 0)
                r_hi = min(int(np.ceil(max(a[1], b[1]) - 0.5)) - first_row, n_rows)
                for r in range(r_lo, r_hi):
                    if filling:
                        y = first_row + r + 0.5
                        xs[fill[r]] = a[0] + (y - a[1]) / (b[1] - a[1]) * (b[0] - a[0])
                        fill[r] += 1
                    else:
                        counts[r] += 1
    for r in range(n_rows):
        xs[offsets[r]:offsets[r + 1]] = np.sort(xs[offsets[r]:offsets[r + 1]])
    return xs, offsets


@njit(cache=True)
def overlap_rows_kernel(xy, starts, outline_xs, outline_offsets, first_row):
    """Estimate the area of a stack's union and of its overlap with an outline, by rows.

    The stack is ``xy`` and ``starts`` (each layer convex); the outline is given by
    its :func:`row_crossings_kernel` from ``first_row``. Each pixel row's centre line
    crosses every layer in one interval; their union's length, and its overlap with
    the outline's intervals, summed over the rows are the areas (the midpoint rule:
    off only by the rows that hold a corner). Returns ``(union, overlap)``.
    O(n_rows (P V + P log P + C)) for P layers of V corners and C crossings a row.
    """
    n = starts.shape[0] - 1
    n_rows = outline_offsets.shape[0] - 1
    top = np.full(n, np.inf)
    bottom = np.full(n, -np.inf)
    for k in range(n):
        for j in range(starts[k], starts[k + 1]):
            top[k], bottom[k] = min(top[k], xy[j, 1]), max(bottom[k], xy[j, 1])
    lo = np.empty(n)
    hi = np.empty(n)
    union = 0.0
    overlap = 0.0
    for row in range(int(np.ceil(top.min() - 0.5)), int(np.ceil(bottom.max() - 0.5))):
        y = row + 0.5
        m = 0
        for k in range(n):
            if y < top[k] or y >= bottom[k]:
                continue
            s, e = starts[k], starts[k + 1]
            x_lo, x_hi = np.inf, -np.inf
            for j in range(s, e):
                a = xy[j]
                b = xy[s + (j - s + 1) % (e - s)]
                if (a[1] <= y < b[1]) or (b[1] <= y < a[1]):
                    x = a[0] + (y - a[1]) / (b[1] - a[1]) * (b[0] - a[0])
                    x_lo, x_hi = min(x_lo, x), max(x_hi, x)
            if x_lo < x_hi:  # insertion sort by the interval's start (a few layers)
                i = m
                while i > 0 and lo[i - 1] > x_lo:
                    lo[i], hi[i] = lo[i - 1], hi[i - 1]
                    i -= 1
                lo[i], hi[i] = x_lo, x_hi
                m += 1
        if m == 0:
            continue
        r = row - first_row
        inside = r >= 0 and r < n_rows
        c0 = outline_offsets[r] if inside else 0
        c1 = outline_offsets[r + 1] if inside else 0
        i = 0
        while i < m:  # each merged run of intervals [run_lo, run_hi]
            run_lo, run_hi = lo[i], hi[i]
            i += 1
            while i < m and lo[i] <= run_hi:
                run_hi = max(run_hi, hi[i])
                i += 1
            union += run_hi - run_lo
            for c in range(c0, c1 - 1, 2):
                overlap += max(0.0, min(run_hi, outline_xs[c + 1]) - max(run_lo, outline_xs[c]))
    return union, overlap


@njit(cache=True)
def border_share_kernel(points, xy, starts, tolerance, at_least):
    """Return the share of ``points`` within ``tolerance`` of some layer's side.

    The stack is ``xy`` and ``starts`` as in :func:`layer_shadows_kernel`; every
    side counts, hidden or not. 0 as soon as the share ``s`` is sure to leave
    ``2 s / (1 + s)`` (the agreement it bounds) short of ``at_least``. O(m V) for m
    points.
    """
    a = np.empty_like(xy)
    b = np.empty_like(xy)
    for k in range(starts.shape[0] - 1):
        s, e = starts[k], starts[k + 1]
        for j in range(s, e):
            a[j] = xy[j]
            b[j] = xy[s + (j - s + 1) % (e - s)]
    if points.shape[0] == 0:
        return 0.0
    near, whole = _near_distances_while(points, a, b, tolerance, 1.0, at_least)
    return np.mean(near <= tolerance) if whole else 0.0
