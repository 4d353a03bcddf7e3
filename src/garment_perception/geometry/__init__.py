"""Geometry: closed contours, lines, similarity transforms and virtual folding (no images)."""

from garment_perception.geometry.contour import (
    Contour,
    equivalent_major_axis,
    polygon_region,
    resample_closed,
    signed_area,
)
from garment_perception.geometry.folding import (
    AXIS,
    BASE,
    FLAP,
    FoldedPolygon,
    fold_polygon,
    label_outline,
    random_fold_line,
)
from garment_perception.geometry.lines import Line, line_difference
from garment_perception.geometry.transforms import apply_transform, fit_similarity

__all__ = [
    "AXIS",
    "BASE",
    "FLAP",
    "Contour",
    "FoldedPolygon",
    "Line",
    "apply_transform",
    "equivalent_major_axis",
    "fit_similarity",
    "fold_polygon",
    "label_outline",
    "line_difference",
    "polygon_region",
    "random_fold_line",
    "resample_closed",
    "signed_area",
]
