"""Compiled kernel of partial contour matching with delta descriptors.

Private: inputs are contiguous float64 descriptor matrices already checked by
:mod:`garment_perception.shape.delta`; outputs go into arrays the caller allocated.
"""

import numpy as np
from numba import njit

__all__ = ["longest_matches_kernel", "suppress_kernel"]


@njit(cache=True, fastmath=True)
def longest_matches_kernel(dq, dp, max_cost, max_step_cost, min_length, max_length, table,
                           best_len, best_cost):
    """For every start pair ``(a, b)``, the longest run of blocks of equal descriptors.

    The dissimilarity of the ``r`` points of Q from ``a`` on and the ``r`` points of P from
    ``b`` on (both cyclic) is the mean of ``|wrap(dq[a+s, a+t] - dp[b+s, b+t])|`` over the
    ``r x r`` block. For each shift ``k = b - a`` the blocks lie on the diagonal of one
    difference matrix, so one summed-area table of it (``table``, at least
    ``(nq + max_length + 1)^2``) gives every block in O(1): O(np (nq + L)^2) in all, with
    ``L = max_length``, instead of O(nq np L^2) by growing each block.

    The block grows from ``min_length`` points while its mean stays within ``max_cost``
    and the mean over each added point's row and column, against the ``min_length``
    points before it, within ``max_step_cost``; the last length reached is the
    fragment's (so a good fragment does not grow into points of another part that its
    own low cost would hide in the block's mean). Writes ``best_len[a, b]``
    (0 when the ``min_length`` block already costs more) and ``best_cost[a, b]``.
    """
    nq, npp = dq.shape[0], dp.shape[0]
    span = nq + max_length
    two_pi = 2.0 * np.pi
    # unrolled copies so the inner loop reads contiguous memory without modulo
    tq = np.empty((span, span))
    for i in range(span):
        for j in range(span):
            tq[i, j] = dq[i % nq, j % nq]
    tp = np.empty((span + npp, span + npp))
    for i in range(span + npp):
        for j in range(span + npp):
            tp[i, j] = dp[i % npp, j % npp]
    d = np.empty(span)
    for k in range(npp):
        # table[i + 1, j + 1] = sum of |diff| over rows <= i, cols <= j of the unrolled
        # difference matrix: Q index i mod nq against P index (i + k) mod np
        for i in range(span):
            for j in range(span):
                v = abs(tq[i, j] - tp[i + k, j + k])
                d[j] = two_pi - v if v > np.pi else v
            row = 0.0
            for j in range(span):
                row += d[j]
                table[i + 1, j + 1] = table[i, j + 1] + row
        for a in range(nq):
            b = (a + k) % npp
            best_len[a, b] = 0
            best_cost[a, b] = np.inf
            w = min_length
            for r in range(min_length, max_length + 1):
                e = a + r
                total = table[e, e] - table[a, e] - table[e, a] + table[a, a]
                cost = total / (r * r)
                # the new point against the w points before it: its row and column of
                # the last w x w block (a far point's angle hardly moves, so the whole
                # row would let a fragment run on into another part)
                row = table[e, e] - table[e - 1, e] - table[e, e - w] + table[e - 1, e - w]
                col = table[e, e] - table[e - w, e] - table[e, e - 1] + table[e - w, e - 1]
                step = (row + col) / (2 * w - 1)
                if cost > max_cost or (r > min_length and step > max_step_cost):
                    break
                best_len[a, b] = r
                best_cost[a, b] = cost


@njit(cache=True)
def suppress_kernel(qa, b, r, rev, n, m, overlap, limit, keep):
    """Greedy suppression of repeated fragments; see ``delta._suppress``.

    Fragments come best first; fragment ``i`` is dropped when a kept one of the same
    orientation holds more than ``overlap * r[i]`` of its query points and of its
    prototype points. Marks ``keep[i]``; returns how many were kept. O(k M L) for ``k``
    fragments, ``M = limit`` kept and fragments of ``L`` points.
    """
    on_query = np.zeros((limit, n), np.bool_)
    on_proto = np.zeros((limit, m), np.bool_)
    orient = np.zeros(limit, np.bool_)
    kept = 0
    for i in range(len(r)):
        if kept >= limit:
            break
        duplicate = False
        for j in range(kept):
            if orient[j] != rev[i]:
                continue
            shared_q = 0
            shared_p = 0
            for t in range(r[i]):
                q = (qa[i] - t) % n if rev[i] else (qa[i] + t) % n
                if on_query[j, q]:
                    shared_q += 1
                if on_proto[j, (b[i] + t) % m]:
                    shared_p += 1
            if shared_q > overlap * r[i] and shared_p > overlap * r[i]:
                duplicate = True
                break
        if duplicate:
            continue
        for t in range(r[i]):
            q = (qa[i] - t) % n if rev[i] else (qa[i] + t) % n
            on_query[kept, q] = True
            on_proto[kept, (b[i] + t) % m] = True
        orient[kept] = rev[i]
        keep[i] = True
        kept += 1
    return kept
