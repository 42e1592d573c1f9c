"""The checker's one geometric test: where a straight segment enters an open box (slab clipping)."""

from __future__ import annotations

import math

from ..world import Pt


def segment_entry(a: Pt, b: Pt, lo: Pt, hi: Pt) -> float | None:
    """Where the segment a-b enters the open box (lo, hi), as its parameter in [0, 1), or None if it does not."""
    t_enter, t_exit = -math.inf, math.inf
    for axis in (0, 1):
        delta = b[axis] - a[axis]
        if delta == 0:
            if not lo[axis] < a[axis] < hi[axis]:
                return None
            continue
        t1, t2 = (lo[axis] - a[axis]) / delta, (hi[axis] - a[axis]) / delta
        t_enter, t_exit = max(t_enter, min(t1, t2)), min(t_exit, max(t1, t2))
    if t_enter < t_exit and t_enter < 1 and t_exit > 0:
        return max(t_enter, 0.0)
    return None


def enters_open_box(a: Pt, b: Pt, lo: Pt, hi: Pt) -> bool:
    """Whether the segment a-b meets the open box (lo, hi)."""
    return segment_entry(a, b, lo, hi) is not None
