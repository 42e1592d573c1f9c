"""Map images made by code, as a map server saves them (0 occupied, 254 free, 205 unknown; row 0 on top),
and the helpers the map tests share."""

from __future__ import annotations

from pathlib import Path

import numpy as np

OCC, FREE, UNSEEN = 0, 254, 205
"""The grey values ROS's map saver writes."""

YAML = (
    "image: {image}\nresolution: {resolution}\norigin: [{ox}, {oy}, 0.0]\noccupied_thresh: 0.65\nfree_thresh: 0.196\nnegate: 0\n"
)


def write_map(folder: Path, pixels: np.ndarray, name: str = "map", resolution: float = 0.05, origin=(0.0, 0.0), **extra) -> Path:
    """A PGM image (PNG for colour or alpha) and its YAML; ``extra`` adds or replaces YAML lines."""
    from PIL import Image

    image = f"{name}.pgm" if pixels.ndim == 2 else f"{name}.png"
    Image.fromarray(pixels).save(folder / image)
    text = YAML.format(image=image, resolution=resolution, ox=origin[0], oy=origin[1])
    for key, value in extra.items():
        lines = [line for line in text.splitlines() if not line.startswith(f"{key}:")]
        text = "\n".join(lines + ([] if value is None else [f"{key}: {value}"])) + "\n"
    path = folder / f"{name}.yaml"
    path.write_text(text)
    return path


def coverage(rects: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """How many rectangles cover each cell."""
    counts = np.zeros(shape, dtype=np.int64)
    for r0, r1, c0, c1 in rects.tolist():
        counts[r0:r1, c0:c1] += 1
    return counts


def floorplan(rows: int = 560, columns: int = 640, seed: int = 7) -> np.ndarray:
    """A SLAM-like map of an office floor: unknown outside, outer walls with ragged faces, rooms with
    doors, furniture, round pillars, unseen patches behind furniture and scan noise."""
    rng = np.random.default_rng(seed)
    img = np.full((rows, columns), UNSEEN, dtype=np.uint8)
    top, left, bottom, right = rows // 20, columns // 20, rows - rows // 20, columns - columns // 20
    img[top:bottom, left:right] = FREE
    wall = max(3, rows // 140)

    def ragged_box(r0: int, r1: int, c0: int, c1: int) -> None:
        img[r0:r1, c0:c1] = OCC
        if r1 - r0 > c1 - c0:  # a vertical wall: bumps on its left and right faces
            bumps = rng.random(r1 - r0) < 0.3
            img[r0:r1, max(c0 - 1, 0)][bumps] = OCC
            img[r0:r1, min(c1, columns - 1)][rng.random(r1 - r0) < 0.3] = OCC
        else:
            img[max(r0 - 1, 0), c0:c1][rng.random(c1 - c0) < 0.3] = OCC
            img[min(r1, rows - 1), c0:c1][rng.random(c1 - c0) < 0.3] = OCC

    for r0, r1, c0, c1 in (
        (top, top + wall, left, right),
        (bottom - wall, bottom, left, right),
        (top, bottom, left, left + wall),
        (top, bottom, right - wall, right),
    ):
        ragged_box(r0, r1, c0, c1)
    # rooms: a grid of interior walls, each with a door
    room_rows = np.linspace(top, bottom, 4).astype(int)[1:-1]
    room_cols = np.linspace(left, right, 5).astype(int)[1:-1]
    door = max(8, rows // 35)
    for r in room_rows:
        ragged_box(r, r + wall, left, right)
        for c in np.linspace(left, right, 9).astype(int)[1::2]:
            img[r - 1 : r + wall + 1, c : c + door] = FREE
    for c in room_cols:
        ragged_box(top, bottom, c, c + wall)
        for r in np.linspace(top, bottom, 7).astype(int)[1::2]:
            img[r : r + door, c - 1 : c + wall + 1] = FREE
    # furniture, with the space behind it unseen
    for _ in range(rows * columns // 6000):
        h, w = rng.integers(4, rows // 25 + 5), rng.integers(4, columns // 25 + 5)
        r, c = rng.integers(top + wall + 2, bottom - wall - h - 2), rng.integers(left + wall + 2, right - wall - w - 2)
        img[r : r + h, c : c + w] = OCC
        if rng.random() < 0.4:
            img[r + h : r + h + 3, c : c + w] = UNSEEN
    # pillars: discs, which come out as staircases
    yy, xx = np.mgrid[0:rows, 0:columns]
    for _ in range(12):
        r, c, radius = rng.integers(top + 20, bottom - 20), rng.integers(left + 20, right - 20), rng.integers(3, 7)
        img[(yy - r) ** 2 + (xx - c) ** 2 <= radius**2] = OCC
    # scan noise: single occupied cells in free space
    noise = (rng.random((rows, columns)) < 0.0005) & (img == FREE)
    img[noise] = OCC
    return img
