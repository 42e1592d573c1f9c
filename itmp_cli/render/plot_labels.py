"""Labels of the picture placed where they hide the least: beside their points, off the markers, the
other labels and, where they can, the path."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.backend_bases import RendererBase
    from matplotlib.transforms import Bbox

# Where a label may sit relative to its point, in points, most preferred first.
_DIRECTIONS = [(1, 1), (-1, 1), (1, -1), (-1, -1), (1, 0), (-1, 0), (0, 1), (0, -1)]
_CANDIDATES = [(dx * d, dy * d) for d in (5.0, 12.0, 22.0, 36.0) for dx, dy in _DIRECTIONS]
_MARKER_HALF = 4.0  # points: the room a marker takes, which labels keep clear of
_LINE_COST = 3.0  # a pixel of line under a label costs like this many square pixels of overlap


@dataclass
class Label:
    """A text to put near ``anchor`` (data coordinates), wherever it overlaps the least."""

    anchor: tuple[float, float]
    text: str
    style: dict[str, Any]


@dataclass
class Scene:
    """What the label placer needs: the labels, most important first, and the markers and lines to keep clear."""

    labels: list[Label] = field(default_factory=list)
    markers: list[tuple[float, float]] = field(default_factory=list)
    lines: list[tuple[tuple[float, float], tuple[float, float]]] = field(default_factory=list)


def place_labels(ax: Axes, scene: Scene, renderer: RendererBase) -> None:
    """Greedy placement: each label takes the first nearby spot that covers nothing, else the least bad.

    The cost of a spot is the area it shares with markers and labels already placed, plus a little for
    each pixel of line under it, so labels keep off the path when they can. A label pushed away from
    its point gets a leader line, so it cannot be read as another point's.
    """
    from matplotlib.transforms import Bbox

    frame = ax.get_window_extent(renderer)
    half = _MARKER_HALF * ax.figure.dpi / 72
    taken: list[Bbox] = [t.get_window_extent(renderer) for t in ax.texts]
    for p in scene.markers:
        x, y = ax.transData.transform(p)
        taken.append(Bbox.from_extents(x - half, y - half, x + half, y + half))
    lines = [(tuple(ax.transData.transform(a)), tuple(ax.transData.transform(b))) for a, b in scene.lines]
    for label in scene.labels:
        probe = ax.annotate(label.text, label.anchor, xytext=(0, 0), textcoords="offset points", **label.style)
        best: tuple[float, tuple[float, float], Bbox] | None = None
        for offset in _CANDIDATES:
            probe.xyann = offset
            probe.set(**_alignment(offset))
            box = probe.get_window_extent(renderer).padded(1)
            cost = sum(_overlap(box, t) for t in taken) + _LINE_COST * sum(_clipped_length(box, *ln) for ln in lines)
            cost += 0.0 if _inside(box, frame) else 1e9
            if best is None or cost < best[0]:
                best = (cost, offset, box)
            if cost == 0:
                break
        probe.remove()
        assert best is not None
        _, offset, box = best
        near = math.hypot(*offset) <= math.hypot(*_CANDIDATES[0])
        leader = None if near else dict(arrowstyle="-", color=label.style["color"], linewidth=0.6, shrinkA=0, shrinkB=3)
        ax.annotate(
            label.text,
            label.anchor,
            xytext=offset,
            textcoords="offset points",
            zorder=9,
            bbox=dict(boxstyle="round,pad=0.15", facecolor="white", edgecolor="none", alpha=0.8),
            arrowprops=leader,
            **_alignment(offset),
            **label.style,
        )
        taken.append(box)


def _alignment(offset: tuple[float, float]) -> dict[str, str]:
    """Alignment that makes a label grow away from its point."""
    dx, dy = offset
    return {
        "horizontalalignment": "left" if dx > 0 else "right" if dx < 0 else "center",
        "verticalalignment": "bottom" if dy > 0 else "top" if dy < 0 else "center",
    }


def _overlap(a: Bbox, b: Bbox) -> float:
    w = min(a.x1, b.x1) - max(a.x0, b.x0)
    h = min(a.y1, b.y1) - max(a.y0, b.y0)
    return w * h if w > 0 and h > 0 else 0.0


def _inside(box: Bbox, frame: Bbox) -> bool:
    return frame.x0 <= box.x0 and box.x1 <= frame.x1 and frame.y0 <= box.y0 and box.y1 <= frame.y1


def _clipped_length(box: Bbox, a: tuple[float, float], b: tuple[float, float]) -> float:
    """Length of segment ab inside ``box`` (Liang–Barsky clipping)."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    lo, hi = 0.0, 1.0
    for p, q in ((-dx, a[0] - box.x0), (dx, box.x1 - a[0]), (-dy, a[1] - box.y0), (dy, box.y1 - a[1])):
        if p == 0:
            if q < 0:
                return 0.0
        elif p < 0:
            lo = max(lo, q / p)
        else:
            hi = min(hi, q / p)
    return (hi - lo) * math.hypot(dx, dy) if hi > lo else 0.0
