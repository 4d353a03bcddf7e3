"""Garment recognition (report section 4): prototypes, classification, lowest-point regrasps."""

from garment_perception.recognition.classify import UNKNOWN, Classification, classify
from garment_perception.recognition.prototypes import (
    SAME_OUTLINE,
    PrototypeSet,
    cost_matrix,
    default_prototypes,
    load_prototypes,
    select_prototypes,
)

__all__ = [
    "UNKNOWN",
    "Classification",
    "classify",
    "SAME_OUTLINE",
    "PrototypeSet",
    "cost_matrix",
    "default_prototypes",
    "load_prototypes",
    "select_prototypes",
]
