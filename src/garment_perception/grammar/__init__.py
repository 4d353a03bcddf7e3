"""And-Or graph grammar for flat garments (report section 6): parts, type and hidden parts.

:func:`extract_primitives` finds the Pi and Lambda primitives on a simplified outline;
:func:`report_grammar` writes the rules down as data; :func:`parse` parses bottom-up,
names the type by nearest neighbour on learned attributes and predicts hidden parts
top-down; :func:`train_grammar` learns the attributes from labelled outlines.
"""

from garment_perception.grammar.parse import (
    Configuration,
    GarmentParse,
    ParseParameters,
    parse,
    parse_configurations,
)
from garment_perception.grammar.primitives import (
    LAMBDA,
    PI,
    Primitive,
    PrimitiveSet,
    corner_turns,
    extract_primitives,
    turning_angles,
)
from garment_perception.grammar.rules import (
    AndRule,
    Attribute,
    GarmentType,
    Grammar,
    OrRule,
    Relation,
    report_grammar,
)
from garment_perception.grammar.topdown import HiddenPart
from garment_perception.grammar.train import (
    default_grammar,
    load_grammar,
    save_grammar,
    train_grammar,
)

__all__ = [
    "LAMBDA",
    "PI",
    "AndRule",
    "Attribute",
    "Configuration",
    "GarmentParse",
    "GarmentType",
    "Grammar",
    "HiddenPart",
    "OrRule",
    "ParseParameters",
    "Primitive",
    "PrimitiveSet",
    "Relation",
    "corner_turns",
    "default_grammar",
    "extract_primitives",
    "load_grammar",
    "parse",
    "parse_configurations",
    "report_grammar",
    "save_grammar",
    "train_grammar",
    "turning_angles",
]
