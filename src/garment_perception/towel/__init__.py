"""Hanging towel analysis (report section 3): edges, junctions, layers, topology, grasps.

The chain, one module per stage: the depth front end (:mod:`~.edges`), the
edge-and-junction graph (:mod:`~.graph`: JSON in and out, direction categories), joining
pieces into edges and junctions (:mod:`~.junctions`), layers (:mod:`~.layers`), where the
layers lie on the unfolded towel (:mod:`~.arrangement`), which edge is which side
(:mod:`~.topology`, with its rules and indicators in :mod:`~.indicators`, and beyond the
report the folding of the unfolded towel that shows the edges seen, :mod:`~.synthesis`),
corners and grasp proposals
(:mod:`~.grasp`), and the one-call entry points :func:`analyse_towel` (depth image) and
:func:`analyse_edge_graph` (a graph given by hand, the report's protocol), with
:func:`warm_up` for a camera loop (:mod:`~.analysis`).
"""

from garment_perception.towel.analysis import (
    TowelAnalysis,
    analyse_edge_graph,
    analyse_towel,
    warm_up,
)
from garment_perception.towel.arrangement import LayerArrangement, arrange_layers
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
from garment_perception.towel.grasp import GraspProposal, VisibleCorner
from garment_perception.towel.junctions import link_edges, split_by_direction
from garment_perception.towel.layers import Layer, attach_to_grasp, decompose_layers
from garment_perception.towel.synthesis import FoldExplanation, explain_by_folds
from garment_perception.towel.topology import (
    TopologyParameters,
    TowelConfiguration,
    TowelTopology,
    towel_topology,
)

__all__ = [
    "HORIZONTAL",
    "LEFT",
    "RIGHT",
    "VERTICAL",
    "EdgeGraph",
    "FoldExplanation",
    "GraspProposal",
    "Junction",
    "Layer",
    "LayerArrangement",
    "TopologyParameters",
    "TowelAnalysis",
    "TowelConfiguration",
    "TowelEdge",
    "TowelTopology",
    "VisibleCorner",
    "analyse_edge_graph",
    "analyse_towel",
    "arrange_layers",
    "attach_to_grasp",
    "decompose_layers",
    "direction_category",
    "explain_by_folds",
    "link_edges",
    "read_edge_graph",
    "split_by_direction",
    "towel_topology",
    "warm_up",
]
