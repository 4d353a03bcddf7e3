"""Hanging towel analysis (report section 3): edges, junctions, layers, topology, grasps.

Built so far: the edge-and-junction graph (:mod:`~garment_perception.towel.graph`: JSON
in and out, direction categories) and the joining of edge pieces into edges and
junctions (:mod:`~garment_perception.towel.junctions`). Layers, topology and the depth
front end come next (issue 7).
"""

from garment_perception.towel.graph import (
    HORIZONTAL,
    LEFT,
    RIGHT,
    VERTICAL,
    EdgeGraph,
    Junction,
    TowelEdge,
    direction_category,
    read_edge_graph,
)
from garment_perception.towel.junctions import link_edges, split_by_direction

__all__ = [
    "HORIZONTAL",
    "LEFT",
    "RIGHT",
    "VERTICAL",
    "EdgeGraph",
    "Junction",
    "TowelEdge",
    "direction_category",
    "link_edges",
    "read_edge_graph",
    "split_by_direction",
]
