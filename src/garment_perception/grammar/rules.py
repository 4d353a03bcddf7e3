"""The And-Or grammar as data: terminals, And-rules with spatial relations, Or-rules, types.

The parser (:mod:`garment_perception.grammar.parse`) knows no garment: everything it needs
is in a :class:`Grammar`, and a new garment type is a new :class:`GarmentType` (and, if its
structure is new, a few :class:`AndRule` s), never new parser code. A grammar is a plain
dictionary in JSON (:meth:`Grammar.to_dict`, :meth:`Grammar.from_dict`).

Configurations are *bindings* of role names to primitives. An And-rule renames the roles
of each child configuration into its own; two children that give a role the same name must
bind it to the same primitive (that is how "sharing the same Lambda" is written), and
different names must bind different primitives. Relations are evaluated in the garment's
frame (x right, y down, the garment's top up), by name, on the bound primitives.

:func:`report_grammar` writes down the report's rules 1-7, its "Trousers" and "Shirt"
configurations (section 6.4), and, beyond it, a "Quad" for skirts and towels and the
types T-shirt, long sleeve, shorts, skirt and towel with their attributes.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from garment_perception.grammar.primitives import LAMBDA, PI

__all__ = [
    "ATTRIBUTE_OFFSET",
    "attribute_space",
    "from_attribute_space",
    "Attribute",
    "AndRule",
    "OrRule",
    "Relation",
    "GarmentType",
    "Grammar",
    "RELATIONS",
    "report_grammar",
    "measure",
]


@dataclass(frozen=True)
class Relation:
    """A spatial relation between bound primitives, checked by name.

    Attributes
    ----------
    name : str
        A key of :data:`RELATIONS`.
    roles : tuple of str
        The roles (of the rule that holds the relation) it is evaluated on.
    params : tuple of (str, float)
        Keyword parameters, e.g. ``(("tolerance", 60.0),)``.
    """

    name: str
    roles: tuple
    params: tuple = ()

    def holds(self, frame: dict, binding: dict) -> bool:
        """Evaluate the relation on the primitives (in the frame) its roles are bound to."""
        prims = [frame[binding[r]] for r in self.roles]
        return RELATIONS[self.name](*prims, **dict(self.params))


@dataclass(frozen=True)
class AndRule:
    """A configuration made of child configurations (an And-node).

    Attributes
    ----------
    name : str
        The symbol it produces, e.g. ``"config1"``.
    children : tuple of (str, tuple of (str, str))
        Each child's symbol and its role renaming ``(child_role, role)``; a terminal's one
        role is ``"self"``.
    relations : tuple of Relation
    """

    name: str
    children: tuple
    relations: tuple = ()

    @property
    def roles(self) -> tuple:
        """The roles of this rule, in the order the children name them."""
        seen = []
        for _, renaming in self.children:
            for _, role in renaming:
                if role not in seen:
                    seen.append(role)
        return tuple(seen)


@dataclass(frozen=True)
class OrRule:
    """A choice between symbols with the same roles (an Or-node)."""

    name: str
    alternatives: tuple


@dataclass(frozen=True)
class Attribute:
    """A scale-invariant attribute of a configuration: the ratio of two measures.

    Attributes
    ----------
    name : str
    numerator, denominator : tuple
        Measures for :func:`measure`, e.g. ``("width", "left_hem")``.
    hand_range : tuple of float
        The range an engineer sets from the report and human proportions, used when no
        learned range is given.
    hard : bool
        A consistency constraint (the two legs as long as each other): a configuration
        outside its range is not a parse at all, so the parser has to explain it another
        way, e.g. with one leg folded and its hem hidden.
    """

    name: str
    numerator: tuple
    denominator: tuple
    hand_range: tuple
    hard: bool = False


@dataclass(frozen=True)
class GarmentType:
    """A garment type: which symbol derives it, its roles, attributes and landmarks.

    Attributes
    ----------
    name : str
        ``"trousers"``, ``"tshirt"``, ...
    symbol : str
        The Or- or And-symbol whose configurations are this type's full parses.
    family : str
        ``"bottoms"`` or ``"tops"`` (or another grouping, for coarse scores).
    attributes : tuple of Attribute
    landmarks : tuple of (str, str)
        ``(point, landmark name)``: which role point is which named landmark of the CTU
        CloPeMa convention for a garment facing the camera (the wearer's left is the
        image's right).
    variants : tuple of str
        Other symbols whose full configurations are also this type, seen another way
        (a top with its sleeves folded in, trousers with the legs together); their
        attributes are the type's attributes their roles allow.
    mirror : tuple of (str, str)
        Roles that are each other's mirror image across the garment's axis (the legs'
        hems, the sleeves): a hidden one is predicted as the reflection of the other.
    axis : tuple of tuple of str
        Groups of roles whose mean point lies on that axis (the waist's centre and the
        crotch; the hem's centre and the armpits' midpoint).
    """

    name: str
    symbol: str
    family: str
    attributes: tuple
    landmarks: tuple = ()
    variants: tuple = ()
    mirror: tuple = ()
    axis: tuple = ()


@dataclass(frozen=True)
class Grammar:
    """A whole grammar: terminals, rules and types, and optionally what training learnt.

    Attributes
    ----------
    terminals : tuple of (str, str)
        ``(symbol, primitive kind)``.
    rules : tuple of AndRule or OrRule
        In an order where every rule comes after the rules of its children.
    types : tuple of GarmentType
    learned : dict
        Per type name: ``ranges`` (attribute name -> [lo, hi]), ``samples`` (training
        attribute vectors, log ratios), ``scale`` (per attribute), ``mean_shape`` and
        ``shape_std`` (role points), ``points`` (their names). Empty if not trained.
    """

    terminals: tuple
    rules: tuple
    types: tuple
    learned: dict = field(default_factory=dict)

    def rule(self, name: str):
        """Return the And- or Or-rule that produces symbol ``name``."""
        for r in self.rules:
            if r.name == name:
                return r
        raise KeyError(name)

    def type(self, name: str) -> GarmentType:
        """Return the garment type ``name``; ValueError lists the known ones."""
        for t in self.types:
            if t.name == name:
                return t
        raise ValueError(f"the grammar has no type {name!r}; it has "
                       f"{', '.join(t.name for t in self.types)}")

    def roles(self, symbol: str) -> tuple:
        """Return the roles a symbol's configurations bind."""
        for s, _ in self.terminals:
            if s == symbol:
                return ("self",)
        r = self.rule(symbol)
        return r.roles if isinstance(r, AndRule) else self.roles(r.alternatives[0])

    def role_kind(self, symbol: str, role: str) -> str:
        """Return the primitive kind (``"pi"`` or ``"lambda"``) a role of a symbol binds."""
        kinds = dict(self.terminals)
        if symbol in kinds:
            return kinds[symbol]
        rule = self.rule(symbol)
        if isinstance(rule, OrRule):
            return self.role_kind(rule.alternatives[0], role)
        for child, renaming in rule.children:
            for child_role, r in renaming:
                if r == role:
                    return self.role_kind(child, child_role)
        raise KeyError(f"symbol {symbol!r} has no role {role!r}")

    def with_learned(self, learned: dict) -> Grammar:
        """Return the same grammar with ``learned`` as what it learnt."""
        return Grammar(self.terminals, self.rules, self.types, learned)

    def to_dict(self) -> dict:
        """Return the grammar as plain lists and dicts (JSON-ready)."""

        def rule(r):
            if isinstance(r, OrRule):
                return {"or": r.name, "alternatives": list(r.alternatives)}
            return {"and": r.name,
                    "children": [[s, [list(p) for p in ren]] for s, ren in r.children],
                    "relations": [[x.name, list(x.roles), dict(x.params)]
                                  for x in r.relations]}

        return {
            "terminals": [list(t) for t in self.terminals],
            "rules": [rule(r) for r in self.rules],
            "types": [{"name": t.name, "symbol": t.symbol, "family": t.family,
                       "attributes": [{"name": a.name, "numerator": _listed(a.numerator),
                                       "denominator": _listed(a.denominator),
                                       "hand_range": list(a.hand_range),
                                       "hard": a.hard}
                                      for a in t.attributes],
                       "landmarks": [list(x) for x in t.landmarks],
                       "variants": list(t.variants),
                       "mirror": [list(x) for x in t.mirror],
                       "axis": [list(x) for x in t.axis]} for t in self.types],
            "learned": self.learned,
        }

    @classmethod
    def from_dict(cls, data: dict) -> Grammar:
        """Build a grammar from :meth:`to_dict`'s output."""
        rules = []
        for r in data["rules"]:
            if "or" in r:
                rules.append(OrRule(r["or"], tuple(r["alternatives"])))
            else:
                rules.append(AndRule(
                    r["and"],
                    tuple((s, tuple(tuple(p) for p in ren)) for s, ren in r["children"]),
                    tuple(Relation(n, tuple(roles), tuple(sorted(params.items())))
                          for n, roles, params in r["relations"])))
        types = tuple(
            GarmentType(t["name"], t["symbol"], t["family"],
                        tuple(Attribute(a["name"], _tupled(a["numerator"]),
                                        _tupled(a["denominator"]), tuple(a["hand_range"]),
                                        bool(a.get("hard", False)))
                              for a in t["attributes"]),
                        tuple(tuple(x) for x in t["landmarks"]),
                        tuple(t.get("variants", ())),
                        tuple(tuple(x) for x in t.get("mirror", ())),
                        tuple(tuple(x) for x in t.get("axis", ())))
            for t in data["types"])
        return cls(tuple(tuple(t) for t in data["terminals"]), tuple(rules), types,
                   dict(data.get("learned", {})))


def _listed(m):
    return [_listed(x) if isinstance(x, tuple) else x for x in m]


def _tupled(m):
    return tuple(_tupled(x) if isinstance(x, list) else x for x in m)


# ----------------------------------------------------------------------------------------
# Relations, on primitives in the garment's frame (x right, y down; "up" is -90 degrees).
# Each takes FramePrimitive objects (``centre``, ``direction``, ``vertices``) and keywords.

def _angle_between(a: float, b: float) -> float:
    """Absolute difference of two directions, degrees in [0, 180]."""
    return abs((np.degrees(a - b) + 180.0) % 360.0 - 180.0)


def _is_above(a, b, *, margin: float = 0.0) -> bool:
    """``a``'s centre lies above ``b``'s (by ``margin`` garment sizes)."""
    return bool(a.centre[1] < b.centre[1] - margin * a.size)


def _spans(a, b) -> bool:
    """Check that ``b``'s centre lies between ``a``'s corners across the frame."""
    xs = a.corners[:, 0]
    return bool(xs.min() <= b.centre[0] <= xs.max())


def _in_sector(a, b, *, start: float, stop: float) -> bool:
    """Check that the direction from ``b``'s centre to ``a``'s is in [start, stop].

    Degrees, y down: 0 is right, 90 is down.
    """
    d = a.centre - b.centre
    ang = np.degrees(np.arctan2(d[1], d[0]))
    return bool(any(start <= ang + k <= stop for k in (-360.0, 0.0, 360.0)))


def _same_direction(a, b, *, tolerance: float = 60.0) -> bool:
    """Check that the two primitives point the same way, within ``tolerance`` degrees."""
    return _angle_between(a.direction, b.direction) <= tolerance


def _opposite_direction(a, b, *, tolerance: float = 60.0) -> bool:
    """Check that the two primitives point opposite ways, within ``tolerance`` degrees."""
    return _angle_between(a.direction, b.direction) >= 180.0 - tolerance


def _points(a, *, direction: float, tolerance: float = 45.0) -> bool:
    """Check that the primitive points towards ``direction`` degrees (-90 is up)."""
    return _angle_between(a.direction, np.radians(direction)) <= tolerance


def _joined_by_sides(a, b, *, max_turn: float = 45.0) -> bool:
    """Check that two Pis are joined by nearly straight stretches of outline.

    A trapezoid: the sides from one Pi to the other turn less than ``max_turn`` degrees
    in total.
    """
    return bool(a.side_turn(a.vertices[1], b.vertices[0]) <= max_turn
                and a.side_turn(b.vertices[1], a.vertices[0]) <= max_turn)


#: Relations by name; a grammar refers to them by these keys.
RELATIONS = {
    "above": _is_above,
    "spans": _spans,
    "in_sector": _in_sector,
    "same_direction": _same_direction,
    "opposite_direction": _opposite_direction,
    "points": _points,
    "joined_by_sides": _joined_by_sides,
}


# ----------------------------------------------------------------------------------------
# Measures: distances between role points in the garment's frame.

#: Attributes are compared as ``log(value + ATTRIBUTE_OFFSET)``: ratios on a log scale,
#: while an offset from the garment's middle that is nearly 0 stays finite.
ATTRIBUTE_OFFSET = 0.1


def attribute_space(values) -> np.ndarray:
    """Map attribute values (NaN kept) to the space where they are compared.

    Examples
    --------
    >>> attribute_space([0.0, 0.95]).round(3)
    array([-2.303,  0.049])
    """
    v = np.clip(np.asarray(values, dtype=np.float64), 0.0, 1e6)
    return np.log(v + ATTRIBUTE_OFFSET)


def from_attribute_space(x) -> np.ndarray:
    """Invert :func:`attribute_space`."""
    return np.exp(np.asarray(x, dtype=np.float64)) - ATTRIBUTE_OFFSET

def measure(spec: tuple, point, outline_extent) -> float:
    """Evaluate a measure of a configuration.

    Parameters
    ----------
    spec : tuple
        ``("width", role)``: a Pi's corner distance; ``("dist", p, q)``: distance between
        two points; ``("dy", p, q)``: their vertical distance in the frame;
        ``("offset", p)``: the horizontal distance of a point from the middle of the
        outline's extent (a folded leg moves the centroid, not the extent); ``("mean", m1,
        m2, ...)``: the mean of measures; ``("height",)``, ``("breadth",)``: the outline's
        extent in the frame. A point is ``"role"`` (a Lambda's apex or a Pi's centre) or
        a Pi's corner: ``"role.left"``, ``"role.right"`` (on that side in the frame),
        ``"role.inner"``, ``"role.outer"`` (nearer to, farther from the outline's
        centroid).
    point : callable
        Maps a point name to its ``(x, y)`` in the frame.
    outline_extent : tuple of float
        ``(breadth, height, middle)`` of the outline in the frame: its extent and the
        x of the middle of its extent.

    Returns
    -------
    float

    Examples
    --------
    >>> pts = {"a": np.array([0.0, 0.0]), "b": np.array([3.0, 4.0])}
    >>> measure(("dist", "a", "b"), pts.__getitem__, (1.0, 1.0, 0.0))
    5.0
    """
    kind = spec[0]
    if kind == "width":
        return float(np.hypot(*(point(spec[1] + ".right") - point(spec[1] + ".left"))))
    if kind == "dist":
        return float(np.hypot(*(point(spec[1]) - point(spec[2]))))
    if kind == "dy":
        return float(abs(point(spec[1])[1] - point(spec[2])[1]))
    if kind == "offset":
        return float(abs(point(spec[1])[0] - outline_extent[2]))
    if kind == "mean":
        return float(np.mean([measure(s, point, outline_extent) for s in spec[1:]]))
    if kind == "height":
        return float(outline_extent[1])
    if kind == "breadth":
        return float(outline_extent[0])
    raise ValueError(f"unknown measure {kind!r}")


def measure_roles(spec: tuple) -> set:
    """Return the roles a measure reads."""
    kind = spec[0]
    if kind in ("height", "breadth"):
        return set()
    if kind == "mean":
        return set().union(*(measure_roles(s) for s in spec[1:]))
    return {p.split(".")[0] for p in spec[1:]}


# ----------------------------------------------------------------------------------------
# The report's grammar, extended.

def _and(name, children, *relations):
    return AndRule(name, tuple((s, tuple(ren.items())) for s, ren in children),
                   tuple(relations))


def _rel(name, *roles, **params):
    return Relation(name, roles, tuple(sorted(params.items())))


def report_grammar() -> Grammar:
    """Write down the grammar of report section 6.4, extended to six garment types.

    Rules 1-3 pair a Pi with a Lambda: above it, across it, with the same direction (a
    waist over the crotch), at its bottom right or bottom left with opposite directions
    (a hem below the crotch or an armpit). Rules 4-6 join two of those that share the
    Lambda, rule 7 a rule-2 and a rule-3 configuration that share the Pi (a shirt's hem
    between the armpits). "Trousers" is rule 4 with 5 sharing the rule-1 configuration,
    4 with 6 sharing the rule-2 one, or 5 with 6 sharing the rule-3 one; "Shirt" two
    rule-6 configurations, the rule-2 Pi of one being the rule-3 Pi of the other (the
    hem), or rule 7 with a rule 2 and a rule 3 on its two Lambdas. The frame is the
    garment's, so a waist faces up, a hem down, a crotch or an armpit points up.

    Beyond the report: rules "2s" and "3s" let a sleeve end beside its armpit rather
    than below it (short sleeves lying out sideways) for a third "Shirt" alternative;
    "Quad" is a Pi facing up above one facing down, joined by straight sides (a skirt's
    trapezoid, a towel's rectangle); two variants read a garment whose parts are hidden
    another way: "LegsTogether" (a waist over one broad hem) for trousers and shorts,
    "NeckAndHem" (a hem under the neckline's dent) for tops with the sleeves folded in.

    Returns
    -------
    Grammar
        Without learned attribute ranges (see :func:`~garment_perception.grammar.train.
        train_grammar`); the hand-set ranges are in each :class:`Attribute`.

    Examples
    --------
    >>> g = report_grammar()
    >>> [t.name for t in g.types]
    ['trousers', 'shorts', 'tshirt', 'longsleeve', 'skirt', 'towel']
    >>> g.roles("Trousers")
    ('waist', 'crotch', 'right_hem', 'left_hem')
    """
    terminals = (("Pi", PI), ("Lambda", LAMBDA))
    br = _rel("in_sector", "pi", "lambda", start=10.0, stop=100.0)    # bottom right
    bl = _rel("in_sector", "pi", "lambda", start=80.0, stop=170.0)    # bottom left
    # beyond the report: a short sleeve lying out sideways ends beside the armpit, up to
    # 60 degrees above it
    side_r = _rel("in_sector", "pi", "lambda", start=-60.0, stop=100.0)
    side_l = _rel("in_sector", "pi", "lambda", start=80.0, stop=240.0)
    # the frame is the garment's: a waist faces up, hems down, crotch and armpits point
    # up into the cloth (what "above" and "bottom right" already assume)
    up_pi = _rel("points", "pi", direction=-90.0, tolerance=45.0)
    down_pi = _rel("points", "pi", direction=90.0, tolerance=60.0)
    up_lambda = _rel("points", "lambda", direction=-90.0, tolerance=80.0)
    rules = (
        _and("config1", [("Pi", {"self": "pi"}), ("Lambda", {"self": "lambda"})],
             _rel("above", "pi", "lambda"), _rel("spans", "pi", "lambda"),
             _rel("same_direction", "pi", "lambda", tolerance=40.0), up_pi),
        _and("config2", [("Pi", {"self": "pi"}), ("Lambda", {"self": "lambda"})],
             br, _rel("opposite_direction", "pi", "lambda", tolerance=80.0), down_pi,
             up_lambda),
        _and("config3", [("Pi", {"self": "pi"}), ("Lambda", {"self": "lambda"})],
             bl, _rel("opposite_direction", "pi", "lambda", tolerance=80.0), down_pi,
             up_lambda),
        _and("config4", [("config1", {"pi": "top", "lambda": "lambda"}),
                         ("config2", {"pi": "right", "lambda": "lambda"})]),
        _and("config5", [("config1", {"pi": "top", "lambda": "lambda"}),
                         ("config3", {"pi": "left", "lambda": "lambda"})]),
        _and("config6", [("config2", {"pi": "right", "lambda": "lambda"}),
                         ("config3", {"pi": "left", "lambda": "lambda"})]),
        _and("config7", [("config2", {"pi": "pi", "lambda": "left_lambda"}),
                         ("config3", {"pi": "pi", "lambda": "right_lambda"})]),
        _and("config2s", [("Pi", {"self": "pi"}), ("Lambda", {"self": "lambda"})],
             side_r, _rel("opposite_direction", "pi", "lambda"), up_lambda),
        _and("config3s", [("Pi", {"self": "pi"}), ("Lambda", {"self": "lambda"})],
             side_l, _rel("opposite_direction", "pi", "lambda"), up_lambda),
        _and("trousers_4_5", [
            ("config4", {"top": "waist", "lambda": "crotch", "right": "right_hem"}),
            ("config5", {"top": "waist", "lambda": "crotch", "left": "left_hem"})]),
        _and("trousers_4_6", [
            ("config4", {"top": "waist", "lambda": "crotch", "right": "right_hem"}),
            ("config6", {"lambda": "crotch", "right": "right_hem", "left": "left_hem"})]),
        _and("trousers_5_6", [
            ("config5", {"top": "waist", "lambda": "crotch", "left": "left_hem"}),
            ("config6", {"lambda": "crotch", "right": "right_hem", "left": "left_hem"})]),
        OrRule("Trousers", ("trousers_4_5", "trousers_4_6", "trousers_5_6")),
        _and("shirt_6_6", [
            ("config6", {"lambda": "left_armpit", "left": "left_sleeve", "right": "hem"}),
            ("config6", {"lambda": "right_armpit", "left": "hem",
                         "right": "right_sleeve"})]),
        _and("shirt_7_2_3", [
            ("config7", {"pi": "hem", "left_lambda": "left_armpit",
                         "right_lambda": "right_armpit"}),
            ("config3", {"lambda": "left_armpit", "pi": "left_sleeve"}),
            ("config2", {"lambda": "right_armpit", "pi": "right_sleeve"})]),
        _and("shirt_7_sleeves", [
            ("config7", {"pi": "hem", "left_lambda": "left_armpit",
                         "right_lambda": "right_armpit"}),
            ("config3s", {"lambda": "left_armpit", "pi": "left_sleeve"}),
            ("config2s", {"lambda": "right_armpit", "pi": "right_sleeve"})]),
        OrRule("Shirt", ("shirt_6_6", "shirt_7_2_3", "shirt_7_sleeves")),
        _and("Quad", [("Pi", {"self": "top"}), ("Pi", {"self": "bottom"})],
             _rel("points", "top", direction=-90.0), _rel("points", "bottom", direction=90.0),
             _rel("above", "top", "bottom"), _rel("joined_by_sides", "top", "bottom")),
        # variants, beyond the report: trousers lying with the legs together (the crotch
        # hidden) are a waist over one broad hem; a top with its sleeves folded in is a
        # hem under the dent of the neckline
        _and("LegsTogether", [("Pi", {"self": "waist"}), ("Pi", {"self": "hems"})],
             _rel("points", "waist", direction=-90.0),
             _rel("points", "hems", direction=90.0), _rel("above", "waist", "hems"),
             _rel("joined_by_sides", "waist", "hems")),
        _and("NeckAndHem", [("Pi", {"self": "hem"}), ("Lambda", {"self": "neck"})],
             _rel("points", "hem", direction=90.0),
             _rel("points", "neck", direction=90.0, tolerance=45.0),
             _rel("above", "neck", "hem"), _rel("spans", "hem", "neck")),
    )
    types = (
        GarmentType("trousers", "Trousers", "bottoms", _legs(long=True), _pants_landmarks(),
                    ("LegsTogether",), *_LEG_SYMMETRY),
        GarmentType("shorts", "Trousers", "bottoms", _legs(long=False), _pants_landmarks(),
                    ("LegsTogether",), *_LEG_SYMMETRY),
        GarmentType("tshirt", "Shirt", "tops", _sleeves(long=False), _shirt_landmarks(),
                    ("NeckAndHem",), *_SLEEVE_SYMMETRY),
        GarmentType("longsleeve", "Shirt", "tops", _sleeves(long=True), _shirt_landmarks(),
                    ("NeckAndHem",), *_SLEEVE_SYMMETRY),
        GarmentType("skirt", "Quad", "bottoms", _quad(flare=True), _quad_landmarks()),
        GarmentType("towel", "Quad", "towels", _quad(flare=False), _quad_landmarks()),
    )
    return Grammar(terminals, rules, types)


_ASPECT = ("height",), ("breadth",)
_LEG_SYMMETRY = ((("left_hem", "right_hem"),), (("waist",), ("crotch",)))
_SLEEVE_SYMMETRY = ((("left_sleeve", "right_sleeve"), ("left_armpit", "right_armpit")),
                    (("hem",), ("left_armpit", "right_armpit")))


def _legs(*, long: bool) -> tuple:
    # Hand-set from the report ("leg width over waist near 1/2", "the two legs near 1")
    # and human proportions: trouser legs are about 1.5-2.5 waist widths long, shorts'
    # about 0.4-1.
    outseam = ("mean", ("dist", "waist.left", "left_hem.left"),
               ("dist", "waist.right", "right_hem.right"))
    return (
        Attribute("waist_over_rise", ("width", "waist"), ("dy", "waist", "crotch"),
                  (1.0, 4.0) if long else (0.8, 3.0)),
        Attribute("left_hem_over_waist", ("width", "left_hem"), ("width", "waist"),
                  (0.3, 0.75) if long else (0.4, 0.9)),
        Attribute("right_hem_over_waist", ("width", "right_hem"), ("width", "waist"),
                  (0.3, 0.75) if long else (0.4, 0.9)),
        Attribute("leg_ratio", ("dist", "waist.left", "left_hem.left"),
                  ("dist", "waist.right", "right_hem.right"), (0.8, 1.25), hard=True),
        Attribute("leg_over_waist", outseam, ("width", "waist"),
                  (1.4, 3.0) if long else (0.4, 1.3)),
        Attribute("height_over_breadth", *_ASPECT, (1.2, 3.0) if long else (0.5, 1.4)),
        # beyond the report: attributes a partial parse (the crotch and one hem) still
        # has; the crotch sits on the garment's middle, a hem is a fraction of its breadth
        Attribute("crotch_offset", ("offset", "crotch"), ("breadth",), (0.0, 0.12)),
        Attribute("left_hem_over_breadth", ("width", "left_hem"), ("breadth",),
                  (0.2, 0.6)),
        Attribute("right_hem_over_breadth", ("width", "right_hem"), ("breadth",),
                  (0.2, 0.6)),
        Attribute("hems_over_waist", ("width", "hems"), ("width", "waist"),
                  (0.8, 1.5) if long else (0.9, 1.8)),
        # each leg on its own, so that a partial parse still knows how long a leg is
        Attribute("left_leg_over_waist", ("dist", "waist.left", "left_hem.left"),
                  ("width", "waist"), (1.4, 3.0) if long else (0.4, 1.3)),
        Attribute("right_leg_over_waist", ("dist", "waist.right", "right_hem.right"),
                  ("width", "waist"), (1.4, 3.0) if long else (0.4, 1.3)),
    )


def _sleeves(*, long: bool) -> tuple:
    # Hand-set: a body about as high as wide, the two sides equal (report: "almost equal
    # values"), short sleeves under half the hem width long, long ones over.
    sleeve = ("mean", ("dist", "left_armpit", "left_sleeve"),
              ("dist", "right_armpit", "right_sleeve"))
    return (
        Attribute("armpits_over_hem", ("dist", "left_armpit", "right_armpit"),
                  ("width", "hem"), (0.7, 1.4)),
        Attribute("body_over_hem", ("mean", ("dy", "left_armpit", "hem"),
                                    ("dy", "right_armpit", "hem")),
                  ("width", "hem"), (0.6, 1.8)),
        Attribute("side_ratio", ("dist", "left_armpit", "hem.left"),
                  ("dist", "right_armpit", "hem.right"), (0.8, 1.25), hard=True),
        Attribute("sleeve_over_hem", sleeve, ("width", "hem"),
                  (0.1, 0.6) if not long else (0.5, 1.5)),
        Attribute("sleeve_width_over_hem", ("mean", ("width", "left_sleeve"),
                                            ("width", "right_sleeve")),
                  ("width", "hem"), (0.15, 0.6)),
        Attribute("height_over_breadth", *_ASPECT, (0.6, 1.5) if not long else (0.5, 1.6)),
        # beyond the report, for partial parses: armpits sit off the middle, the hem
        # spans most of the body
        Attribute("left_armpit_offset", ("offset", "left_armpit"), ("breadth",),
                  (0.12, 0.45)),
        Attribute("right_armpit_offset", ("offset", "right_armpit"), ("breadth",),
                  (0.12, 0.45)),
        Attribute("hem_over_breadth", ("width", "hem"), ("breadth",), (0.3, 1.0)),
        Attribute("neck_offset", ("offset", "neck"), ("breadth",), (0.0, 0.12)),
        Attribute("left_sleeve_over_hem", ("dist", "left_armpit", "left_sleeve"),
                  ("width", "hem"), (0.1, 0.6) if not long else (0.5, 1.5)),
        Attribute("right_sleeve_over_hem", ("dist", "right_armpit", "right_sleeve"),
                  ("width", "hem"), (0.1, 0.6) if not long else (0.5, 1.5)),
    )


def _quad(*, flare: bool) -> tuple:
    return (
        Attribute("top_over_bottom", ("width", "top"), ("width", "bottom"),
                  (0.4, 0.9) if flare else (0.85, 1.18)),
        Attribute("height_over_bottom", ("dy", "top", "bottom"), ("width", "bottom"),
                  (0.4, 1.5) if flare else (0.3, 3.0)),
        Attribute("side_ratio", ("dist", "top.left", "bottom.left"),
                  ("dist", "top.right", "bottom.right"), (0.8, 1.25)),
        Attribute("height_over_breadth", *_ASPECT, (0.4, 1.5) if flare else (0.3, 3.0)),
    )


def _pants_landmarks() -> tuple:
    # Facing the camera, the wearer's right leg is on the image's left.
    return (("left_hem.left", "right-leg-outer"), ("left_hem.right", "right-leg-inner"),
            ("crotch", "crotch"), ("right_hem.left", "left-leg-inner"),
            ("right_hem.right", "left-leg-outer"), ("waist.right", "top-left"),
            ("waist.left", "top-right"))


def _shirt_landmarks() -> tuple:
    return (("hem.right", "bottom-left"), ("hem.left", "bottom-right"),
            ("left_armpit", "right-armpit"), ("right_armpit", "left-armpit"),
            ("left_sleeve.inner", "right-sleeve-inner"),
            ("left_sleeve.outer", "right-sleeve-outer"),
            ("right_sleeve.inner", "left-sleeve-inner"),
            ("right_sleeve.outer", "left-sleeve-outer"))


def _quad_landmarks() -> tuple:
    return (("top.left", "top-right"), ("top.right", "top-left"),
            ("bottom.left", "bottom-right"), ("bottom.right", "bottom-left"))
