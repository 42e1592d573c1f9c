"""A ROS map_server map read as the map server reads it: the YAML's keys, the image, and each cell's class.

The rules are nav2's map server's (and ROS 1's map_server's, which they keep): a pixel's shade is the
mean of its colour channels, in trinary mode with the alpha channel averaged in, scaled to [0, 1];
its occupancy is ``p = 1 - shade`` (``p = shade`` with ``negate``); a cell is occupied when
``p > occupied_thresh``, free when ``p < free_thresh``, unknown otherwise. Image row 0 is the top of
the map (the largest y); ``origin`` is the lower-left corner of the bottom-left cell.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ..errors import LocatedInputError, SourceLocation
from ..io_util import read_text

FREE, OCCUPIED, UNKNOWN = 0, 1, 2
"""Cell classes, as stored in ``OccupancyGrid.cells``."""

MODES = ("trinary", "scale")
"""The map modes read; ``raw`` stores occupancy numbers with no thresholds, and is refused."""

REQUIRED = ("image", "resolution", "origin", "occupied_thresh", "free_thresh", "negate")
KEYS = (*REQUIRED, "mode")

_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


class MapError(LocatedInputError):
    """The map's YAML or image is missing, malformed or of a kind this reader refuses (exit 2)."""


@dataclass(frozen=True)
class OccupancyGrid:
    """The classified cells of a map, row 0 at the bottom (as ROS's OccupancyGrid stores them)."""

    cells: np.ndarray
    """uint8 classes FREE, OCCUPIED, UNKNOWN, shape (rows, columns)."""
    resolution: float
    """Metres per cell."""
    origin: tuple[float, float]
    """Metres: the lower-left corner of cell (0, 0)."""
    image: str
    """The image's name as the YAML gives it."""
    mode: str

    @property
    def rows(self) -> int:
        return int(self.cells.shape[0])

    @property
    def columns(self) -> int:
        return int(self.cells.shape[1])


@dataclass(frozen=True)
class _Entry:
    value: Any
    where: SourceLocation


def _read_yaml(path: Path) -> dict[str, _Entry]:
    """The map file's keys with their values and places; unknown, duplicate and missing keys refused."""
    text = read_text(path, "the map file", MapError)
    lines = text.splitlines()

    def where(mark: yaml.Mark) -> SourceLocation:
        return SourceLocation(str(path), mark.line + 1, mark.column + 1, lines[mark.line] if mark.line < len(lines) else "")

    try:
        root = yaml.compose(text, Loader=_LOADER)
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark or e.context_mark
        raise MapError(f"invalid YAML: {e.problem or e}", where(mark) if mark else None) from None
    except (yaml.YAMLError, RecursionError) as e:
        raise MapError(f"invalid YAML: {e}", SourceLocation(str(path), 1, 1)) from None
    if not isinstance(root, yaml.MappingNode):
        raise MapError(f"a map file is a YAML mapping with the keys {', '.join(REQUIRED)}", SourceLocation(str(path), 1, 1))
    constructor = yaml.SafeLoader("")
    entries: dict[str, _Entry] = {}
    for key_node, value_node in root.value:
        key = str(key_node.value)
        if key in entries:
            raise MapError(f"duplicate key '{key}'", where(key_node.start_mark))
        if key not in KEYS:
            raise MapError(f"unknown key '{key}': a map file has {', '.join(KEYS)}", where(key_node.start_mark))
        try:
            value = constructor.construct_object(value_node, deep=True)
        except (yaml.YAMLError, ValueError, RecursionError) as e:
            raise MapError(f"{key}: cannot read this value: {e}", where(value_node.start_mark)) from None
        entries[key] = _Entry(value, where(value_node.start_mark))
    missing = [k for k in REQUIRED if k not in entries]
    if missing:
        raise MapError(
            f"missing key(s) {', '.join(missing)} (a ROS map file has {', '.join(REQUIRED)})", SourceLocation(str(path), 1, 1)
        )
    return entries


def _number(entry: _Entry, key: str) -> float:
    v = entry.value
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise MapError(f"{key}: expected a finite number, got {v!r}", entry.where)
    return float(v)


def _shade(image: Any, mode: str) -> tuple[np.ndarray, np.ndarray | None]:
    """Each pixel's shade in [0, 1] (the map server's mean of channels) and, for scale mode, which pixels
    are not opaque (None when the image has no alpha channel)."""
    if image.mode in ("I;16", "I;16L", "I;16B", "I;16N"):  # 16-bit PGM or PNG
        return np.asarray(image, dtype=np.float64) / 65535.0, None
    if image.mode == "P":
        image = image.convert("RGBA" if "transparency" in image.info else "RGB")
    elif image.mode == "PA":
        image = image.convert("RGBA")
    elif image.mode not in ("L", "LA", "RGB", "RGBA"):
        image = image.convert("RGB")  # 1-bit, CMYK, ...: their colours as RGB
    pixels = np.asarray(image, dtype=np.float64)
    if pixels.ndim == 2:
        return pixels / 255.0, None
    colour = pixels[..., :-1] if image.mode in ("LA", "RGBA") else pixels
    alpha = pixels[..., -1] if image.mode in ("LA", "RGBA") else None
    if colour.shape[-1] == 1:  # LA: the grey value stands for R, G and B alike
        colour = np.repeat(colour, 3, axis=-1)
    if mode == "trinary" and alpha is not None:
        return (colour.sum(axis=-1) + alpha) / 4.0 / 255.0, None
    return colour.mean(axis=-1) / 255.0, None if alpha is None else alpha < 255.0


def _read_image(path: Path, entry: _Entry, mode: str) -> tuple[np.ndarray, np.ndarray | None]:
    from PIL import Image, UnidentifiedImageError

    name = entry.value
    try:
        with Image.open(path) as image:
            image.load()
            return _shade(image, mode)
    except UnidentifiedImageError:
        raise MapError(f"image '{name}' is not an image Pillow can read (PGM, PNG, BMP, ...)", entry.where) from None
    except (ValueError, SyntaxError, EOFError) as e:  # a known format with a broken header or body
        raise MapError(f"image '{name}' is not an image Pillow can read: {e}", entry.where) from None
    except Image.DecompressionBombError as e:
        raise MapError(f"image '{name}' is too large: {e}", entry.where) from None
    except OSError as e:
        raise MapError(f"cannot read image '{name}': {e.strerror or e}", entry.where) from None


def load_map(path: str | Path) -> OccupancyGrid:
    """Read a map_server map (YAML and image) and classify its cells; MapError names the key and line."""
    path = Path(path)
    entries = _read_yaml(path)
    image = entries["image"]
    if not isinstance(image.value, str) or not image.value.strip():
        raise MapError(f"image: expected the image file's name, got {image.value!r}", image.where)
    resolution = _number(entries["resolution"], "resolution")
    if resolution <= 0:
        raise MapError(f"resolution: metres per cell must be positive, got {resolution:g}", entries["resolution"].where)
    origin = entries["origin"]
    if not isinstance(origin.value, list) or len(origin.value) != 3:
        raise MapError(f"origin: expected [x, y, yaw], got {origin.value!r}", origin.where)
    ox, oy, yaw = (_number(_Entry(v, origin.where), "origin") for v in origin.value)
    if yaw != 0.0:
        raise MapError(
            f"origin: yaw {yaw:g} rad: only unrotated maps (yaw 0) are read, since world obstacles are axis-aligned "
            "rectangles; rotate the image and set yaw to 0",
            origin.where,
        )
    occupied = _number(entries["occupied_thresh"], "occupied_thresh")
    free = _number(entries["free_thresh"], "free_thresh")
    for key, value in (("occupied_thresh", occupied), ("free_thresh", free)):
        if not 0.0 <= value <= 1.0:
            raise MapError(f"{key}: a probability in [0, 1], got {value:g}", entries[key].where)
    if free > occupied:
        raise MapError(
            f"free_thresh {free:g} is above occupied_thresh {occupied:g}: free cells must be the less occupied ones",
            entries["free_thresh"].where,
        )
    negate = entries["negate"]
    if negate.value not in (0, 1) or (isinstance(negate.value, float)):
        raise MapError(f"negate: expected 0 or 1 (or false / true), got {negate.value!r}", negate.where)
    mode = entries.get("mode", _Entry("trinary", SourceLocation(str(path), 0, 0)))
    if mode.value == "raw":
        raise MapError(
            "mode: raw maps store occupancy numbers with no thresholds, and are not read; save the map in trinary mode",
            mode.where,
        )
    if mode.value not in MODES:
        raise MapError(f"mode: expected one of trinary, scale, got {mode.value!r}", mode.where)

    image_path = Path(image.value) if Path(image.value).is_absolute() else path.parent / image.value
    shade, translucent = _read_image(image_path, image, mode.value)
    occupancy = shade if bool(negate.value) else 1.0 - shade
    cells = np.full(occupancy.shape, UNKNOWN, dtype=np.uint8)
    cells[occupancy < free] = FREE
    cells[occupancy > occupied] = OCCUPIED
    if translucent is not None:  # scale mode: a pixel that is not opaque is unknown
        cells[translucent] = UNKNOWN
    return OccupancyGrid(np.ascontiguousarray(cells[::-1]), resolution, (ox, oy), image.value, mode.value)
