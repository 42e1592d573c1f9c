"""World files: the models (schema.py), their geometry (shapes.py), the rules across fields
(consistency.py), and safe YAML loading with messages that name the field and line (loading.py)."""

from .consistency import HOME
from .loading import MAX_PROBLEMS, WorldProblems, load_world, parse_world
from .schema import Robot, World
from .shapes import ConvexPolygon, Interval, Pt, Rect, convex_hull, normalise_heading, pose_offset

__all__ = [
    "HOME",
    "MAX_PROBLEMS",
    "ConvexPolygon",
    "Interval",
    "Pt",
    "Rect",
    "Robot",
    "World",
    "WorldProblems",
    "convex_hull",
    "load_world",
    "normalise_heading",
    "parse_world",
    "pose_offset",
]
