import json

import numpy as np
import pytest

from garment_perception.grammar import (
    AndRule,
    Attribute,
    GarmentType,
    Grammar,
    ParseParameters,
    Relation,
    parse,
    report_grammar,
)


def test_the_grammar_is_plain_data_that_survives_json():
    g = report_grammar()
    doc = json.loads(json.dumps(g.to_dict()))
    again = Grammar.from_dict(doc)
    assert again.to_dict() == g.to_dict()
    assert set(again.roles("Shirt")) == {"hem", "left_armpit", "right_armpit",
                                         "left_sleeve", "right_sleeve"}


def test_a_new_type_is_new_data_not_new_parser_code():
    # a "banner": one Pi pointing down below one pointing up, narrower at the bottom
    base = report_grammar()
    banner = GarmentType("banner", "Quad", "flags", (
        Attribute("top_over_bottom", ("width", "top"), ("width", "bottom"), (1.5, 4.0)),))
    g = Grammar(base.terminals, base.rules, (banner,) + base.types[:1])
    outline = [[0, 0], [100, 0], [70, 60], [30, 60]]  # wide top, narrow bottom
    result = parse(np.array(outline, float), g, params=ParseParameters(ranges="hand"))
    assert result.type == "banner" and result.complete
    assert abs(result.attributes["top_over_bottom"] - 2.5) < 1e-6


def test_relations_are_named_and_checked():
    with pytest.raises(KeyError):
        Relation("nowhere", ("pi",)).holds({0: object()}, {"pi": 0})
    rule = report_grammar().rule("config1")
    assert isinstance(rule, AndRule) and rule.roles == ("pi", "lambda")


def test_unknown_type_names_are_refused_with_the_known_ones():
    with pytest.raises(ValueError, match="no type 'dress'.*trousers"):
        report_grammar().type("dress")
