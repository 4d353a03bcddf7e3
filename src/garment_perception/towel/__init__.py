"""Hanging towel analysis (report section 3): edges, junctions, layers, topology, grasps.

Built so far (issue 7, in progress): the edge-and-junction graph
(:mod:`~garment_perception.towel.graph`: JSON in and out, direction categories), the
joining of edge pieces into edges and junctions
(:mod:`~garment_perception.towel.junctions`) and the layer search on a graph
(:mod:`~garment_perception.towel.layers`). The topology, the depth front end and
``analyse_towel`` come next.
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
from garment_perception.towel.layers import Layer, attach_to_grasp, decompose_layers

__all__ = [
    "HORIZONTAL",
    "LEFT",
    "RIGHT",
    "VERTICAL",
    "EdgeGraph",
    "Junction",
    "Layer",
    "TowelEdge",
    "attach_to_grasp",
    "decompose_layers",
    "direction_category",
    "link_edges",
    "read_edge_graph",
    "split_by_direction",
]
