"""Folded garments (report section 5): where the fold axis runs on the unfolded template."""

from garment_perception.folding.detect import FoldCandidate, FoldDetection, detect_fold
from garment_perception.folding.hypotheses import (
    AxisHypothesis,
    aggregate_hypotheses,
    axis_hypotheses,
    candidate_sides,
)
from garment_perception.folding.parameters import FoldParameters
from garment_perception.folding.sequential import FoldSequence, detect_folds
from garment_perception.folding.unfold import UnfoldingMove, height_above_table, unfolding_move

__all__ = [
    "AxisHypothesis",
    "FoldCandidate",
    "FoldDetection",
    "FoldParameters",
    "FoldSequence",
    "UnfoldingMove",
    "aggregate_hypotheses",
    "axis_hypotheses",
    "candidate_sides",
    "detect_fold",
    "detect_folds",
    "height_above_table",
    "unfolding_move",
]
