"""ROS occupancy-grid maps in: a map_server map (YAML + PGM/PNG) becomes a world file (docs/maps.md).

``source`` reads the map and classifies its cells by the map server's rules, ``rectangles`` turns the
occupied cells into few disjoint axis-aligned rectangles, ``writer`` writes the world file.
"""

from __future__ import annotations

from .source import MapError, OccupancyGrid, load_map
from .writer import ImportOptions, import_map

__all__ = ["ImportOptions", "MapError", "OccupancyGrid", "import_map", "load_map"]
