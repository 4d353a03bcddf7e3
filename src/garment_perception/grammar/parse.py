"""Bottom-up parsing, nearest-neighbour inference of the type and top-down prediction.

For each garment the parser builds the grammar's graph on the fly (report section 6.4):
every configuration of every rule that the primitives of *this* outline allow, not the
first found. A full configuration of a type's symbol is a complete parse; the rules below
it give partial parses (a waist, the crotch and one hem), a complete parse read without
one of its Pis another (that Pi may be a fold's edge), and a type's variants (trousers
with the legs together) a third kind. Each candidate is scored by its attributes: the
mean distance to the nearest training configurations of its type (learned grammar) and
how many attributes leave their ranges (a "hard" one out of range rules the candidate
out), the primitives' confidence and the share of roles and attributes missing. The
cheapest candidate whose hidden parts, predicted top-down
(:mod:`~garment_perception.grammar.topdown`), lie out of view names the type.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from garment_perception.geometry import Contour
from garment_perception.grammar.primitives import PI, PrimitiveSet, extract_primitives
from garment_perception.grammar.rules import (
    AndRule,
    Grammar,
    OrRule,
    attribute_space,
    measure,
    measure_roles,
)
from garment_perception.grammar.topdown import (
    _point_getter,
    hidden_out_of_view,
    name_landmarks,
    predict_hidden,
)

__all__ = ["ParseParameters", "Configuration", "GarmentParse", "parse",
           "parse_configurations", "frame_angles", "unknown_threshold"]


@dataclass(frozen=True)
class ParseParameters:
    """Settings of :func:`parse`.

    Attributes
    ----------
    orientation : {"upright", "any"}
        "upright": the garment's top is the image's top (photos); "any": also try the
        three other right-angle turns and the four sides of the minimum-area rectangle,
        and keep the best parse.
    ranges : {"learned", "hand"}
        Score attributes by the ranges and samples training learnt, or by the hand-set
        ranges in the grammar (no nearest neighbour).
    range_weight, confidence_weight, missing_weight : float
        Cost per attribute share out of range, per unit of missing primitive confidence,
        per share of the type's roles missing.
    max_cost : float or None
        Above this fit (see :attr:`GarmentParse.fit`) the answer is "unknown"; None uses
        the learned threshold (or 1.5).
    neighbours : int
        The attribute distance is the mean over this many nearest training
        configurations of the type (1 is the report's nearest neighbour; a few are less
        noisy with partial training parses).
    max_configurations : int
        Per symbol, the most confident configurations kept (bounds the work on a ragged
        outline).
    max_verified : int
        The cheapest candidates checked top-down, in order: the first whose predicted
        hidden parts lie out of view wins (else the cheapest, without predictions).
    primitives : dict
        Keywords for :func:`~garment_perception.grammar.primitives.extract_primitives`.
    scales : tuple of dict
        More keyword sets: the primitives are also extracted with each, and the
        candidates of every set compete (a rounded hem may be a Pi at one scale only).
        The default adds a coarser simplification (3.5 % of ``sqrt(area)``).
    """

    orientation: str = "upright"
    ranges: str = "learned"
    range_weight: float = 2.0
    confidence_weight: float = 0.5
    missing_weight: float = 2.0
    max_cost: float | None = None
    neighbours: int = 5
    max_configurations: int = 300
    max_verified: int = 20
    primitives: dict = field(default_factory=dict)
    scales: tuple = ({"tolerance": 0.035},)

    def __post_init__(self):
        if self.orientation not in ("upright", "any"):
            raise ValueError(f"orientation must be 'upright' or 'any', got {self.orientation!r}")
        if self.ranges not in ("learned", "hand"):
            raise ValueError(f"ranges must be 'learned' or 'hand', got {self.ranges!r}")


class _FramePrimitive:
    """A primitive seen in the garment's frame (what relations and measures read)."""

    __slots__ = ("kind", "corners", "centre", "direction", "vertices", "confidence", "size",
                 "_turns")

    def __init__(self, prim, rotation, origin, phi, size, turns):
        self.kind = prim.kind
        self.corners = (prim.corners - origin) @ rotation.T
        self.centre = self.corners.mean(axis=0)
        self.direction = prim.direction + phi
        self.vertices = prim.vertices
        self.confidence = prim.confidence
        self.size = size
        self._turns = turns

    def side_turn(self, i: int, j: int) -> float:
        """Degrees turned, in absolute value, strictly between vertices i and j (forward)."""
        m = len(self._turns)
        k = (j - i) % m
        idx = (i + 1 + np.arange(max(k - 1, 0))) % m
        return float(np.degrees(np.abs(self._turns[idx]).sum()))

    def point(self, which: str | None) -> np.ndarray:
        if which is None or len(self.corners) == 1:
            return self.centre
        c = self.corners
        if which == "left":
            return c[np.argmin(c[:, 0])]
        if which == "right":
            return c[np.argmax(c[:, 0])]
        norms = np.hypot(c[:, 0], c[:, 1])
        if which == "inner":
            return c[np.argmin(norms)]
        if which == "outer":
            return c[np.argmax(norms)]
        raise ValueError(f"unknown point {which!r}")


@dataclass(frozen=True)
class Configuration:
    """One configuration of a symbol: its role binding and how it was derived.

    Attributes
    ----------
    symbol : str
    binding : tuple of (str, int)
        Role -> index into the primitive set, sorted by role.
    children : tuple of Configuration
        The child configurations (empty for a terminal); for an Or-node, every
        alternative derivation of the same binding.
    confidence : float
        Mean confidence of the bound primitives.
    """

    symbol: str
    binding: tuple
    children: tuple = ()
    confidence: float = 1.0

    @property
    def roles(self) -> dict:
        """Role -> primitive index."""
        return dict(self.binding)

    def tree(self) -> dict:
        """Return the derivation as nested dicts (``symbol``, ``binding``, ``children``)."""
        return {"symbol": self.symbol, "binding": dict(self.binding),
                "children": [c.tree() for c in self.children]}


@dataclass(frozen=True)
class GarmentParse:
    """The answer of :func:`parse`.

    Attributes
    ----------
    type : str
        The garment type, or ``"unknown"``.
    family : str or None
        ``"bottoms"``, ``"tops"``, ... of the type.
    cost : float
        The best candidate's cost, which ranks the candidates (``inf`` when there is
        none): its fit plus a penalty for the roles and attributes it lacks.
    fit : float
        The cost of what the candidate has (attributes, confidence): above the
        threshold the answer is "unknown".
    complete : bool
        Whether every role of the type is bound to a primitive.
    primitives : PrimitiveSet
    roles : dict
        Role -> the bound :class:`~garment_perception.grammar.primitives.Primitive`.
    attributes : dict
        Attribute name -> value (the ratio) on the best candidate.
    configuration : Configuration or None
        The best candidate's derivation (the parse tree).
    hidden : tuple of :class:`~garment_perception.grammar.topdown.HiddenPart`
        Top-down predictions of the roles a partial parse lacks.
    landmarks : dict
        CTU CloPeMa landmark name -> ``(x, y)`` (predicted ones included).
    predicted_landmarks : tuple of str
        Which of :attr:`landmarks` are predicted rather than found.
    orientation : float
        Degrees the image was turned to put the garment's top up.
    alternatives : dict
        Type -> best cost of that type (``inf`` if it has no candidate).
    reason : str
    seconds : dict
    """

    type: str
    family: str | None
    cost: float
    fit: float
    complete: bool
    primitives: PrimitiveSet
    roles: dict
    attributes: dict
    configuration: Configuration | None
    hidden: tuple
    landmarks: dict
    predicted_landmarks: tuple
    orientation: float
    alternatives: dict
    reason: str
    seconds: dict

    @property
    def known(self) -> bool:
        """Whether a type was named."""
        return self.type != "unknown"

    def to_dict(self) -> dict:
        """Return the parse as plain lists and dicts: what ``garment parse --json`` prints."""

        def num(x):
            return None if not np.isfinite(x) else round(float(x), 4)

        return {
            "type": self.type, "family": self.family, "cost": num(self.cost),
            "fit": num(self.fit),
            "complete": self.complete, "orientation_deg": round(self.orientation, 2),
            "roles": {r: p.to_dict() for r, p in self.roles.items()},
            "attributes": {k: num(v) for k, v in self.attributes.items()},
            "hidden": [h.to_dict() for h in self.hidden],
            "landmarks": {k: [round(float(v[0]), 2), round(float(v[1]), 2)]
                          for k, v in self.landmarks.items()},
            "predicted_landmarks": list(self.predicted_landmarks),
            "primitives": [p.to_dict() for p in self.primitives.primitives],
            "tree": self.configuration.tree() if self.configuration else None,
            "alternatives": {k: num(v) for k, v in self.alternatives.items()},
            "reason": self.reason,
            "seconds": {k: round(v, 5) for k, v in self.seconds.items()},
        }


def frame_angles(polygon, orientation: str = "upright") -> list[float]:
    """Rotations (radians) that may put the garment's top up.

    Parameters
    ----------
    polygon : array_like of shape (M, 2)
    orientation : {"upright", "any"}

    Returns
    -------
    list of float
        ``[0]`` for "upright"; else the four right angles and the four turns that align
        a side of the minimum-area bounding rectangle with the frame's axes.

    Examples
    --------
    >>> frame_angles([[0, 0], [0, 1], [1, 1]])
    [0.0]
    """
    if orientation == "upright":
        return [0.0]
    import cv2

    (_, _), (_, _), rect = cv2.minAreaRect(np.asarray(polygon, np.float32))
    base = [k * np.pi / 2 for k in range(4)]
    turned = [np.radians(rect) + k * np.pi / 2 for k in range(4)]
    out = []
    for a in base + turned:
        a = float((a + np.pi) % (2 * np.pi) - np.pi)
        if all(abs((a - b + np.pi) % (2 * np.pi) - np.pi) > np.radians(5) for b in out):
            out.append(a)
    return out


def _in_frame(ps: PrimitiveSet, phi: float):
    c, s = np.cos(phi), np.sin(phi)
    rotation = np.array([[c, -s], [s, c]])
    origin = Contour(ps.polygon).centroid
    prims = [_FramePrimitive(p, rotation, origin, phi, ps.size, ps.turns)
             for p in ps.primitives]
    q = (ps.polygon - origin) @ rotation.T
    lo, hi = q.min(axis=0), q.max(axis=0)
    return prims, rotation, origin, (hi[0] - lo[0], hi[1] - lo[1], (lo[0] + hi[0]) / 2)


def parse_configurations(grammar: Grammar, prims, *, max_configurations: int = 300) -> dict:
    """All configurations of every symbol, bottom-up.

    Parameters
    ----------
    grammar : Grammar
    prims : list
        Primitives in the garment's frame (objects with ``kind``, ``centre``,
        ``direction``, ``confidence``, ``vertices``).
    max_configurations : int
        The most confident configurations kept per symbol.

    Returns
    -------
    dict
        Symbol -> list of :class:`Configuration`, most confident first.

    Notes
    -----
    And-rules are joins on shared role names (hash joins, one child at a time), so a
    rule costs O(product of its children's counts) only in the worst case; the counts are
    bounded by ``max_configurations``.
    """
    out: dict = {}
    for symbol, kind in grammar.terminals:
        out[symbol] = [Configuration(symbol, (("self", i),), (), p.confidence)
                       for i, p in enumerate(prims) if p.kind == kind]
    for rule in grammar.rules:
        if isinstance(rule, OrRule):
            # one configuration per binding; every derivation of it kept as a child
            merged: dict = {}
            for alt in rule.alternatives:
                for cfg in out.get(alt, []):
                    merged.setdefault(cfg.binding, []).append(cfg)
            out[rule.name] = [Configuration(rule.name, b, tuple(kids), kids[0].confidence)
                              for b, kids in merged.items()]
            continue
        out[rule.name] = _join(rule, out, prims, max_configurations)
    return out


def _join(rule: AndRule, out: dict, prims, limit: int) -> list:
    partial = [({}, ())]
    for symbol, renaming in rule.children:
        ren = dict(renaming)
        nxt = []
        for binding, kids in partial:
            for cfg in out.get(symbol, []):
                b = dict(binding)
                ok = True
                for child_role, idx in cfg.binding:
                    role = ren.get(child_role)
                    if role is None:
                        continue
                    if b.get(role, idx) != idx:
                        ok = False
                        break
                    b[role] = idx
                if ok and len(set(b.values())) == len(b):
                    nxt.append((b, kids + (cfg,)))
        partial = nxt
        if not partial:
            return []
    seen, configs = set(), []
    for b, kids in partial:
        key = tuple(sorted(b.items()))
        if key in seen or not all(r.holds(prims, b) for r in rule.relations):
            continue
        seen.add(key)
        conf = float(np.mean([prims[i].confidence for i in b.values()]))
        configs.append(Configuration(rule.name, key, kids, conf))
    configs.sort(key=lambda c: -c.confidence)
    return configs[:limit]


def _alternatives_of(grammar: Grammar, symbol: str) -> list:
    rule = grammar.rule(symbol)
    if isinstance(rule, OrRule):
        return [grammar.rule(a) for a in rule.alternatives]
    return [rule]


def _sub_symbols(grammar: Grammar, symbol: str, renaming: dict, out: list) -> list:
    """Every non-terminal below ``symbol`` with its roles renamed into ``symbol``'s."""
    terminals = {t for t, _ in grammar.terminals}
    for rule in _alternatives_of(grammar, symbol):
        for child, child_renaming in rule.children:
            if child in terminals:
                continue
            ren = {c: renaming[r] for c, r in child_renaming if r in renaming}
            out.append((child, ren))
            _sub_symbols(grammar, child, ren, out)
    return out


def _candidates(grammar: Grammar, gtype, configs: dict) -> list:
    """List a type's candidates as (binding, Configuration, complete, number of roles).

    Its full parses, the partial ones (configurations of the rules below its symbol,
    roles renamed into its own), each full parse without one of its Pis, and the full
    configurations of its variants.
    """
    roles = grammar.roles(gtype.symbol)
    found = [(cfg.roles, cfg, True, len(roles)) for cfg in configs.get(gtype.symbol, [])]
    seen = {tuple(sorted(b.items())) for b, *_ in found}
    for symbol, ren in _sub_symbols(grammar, gtype.symbol, {r: r for r in roles}, []):
        for cfg in configs.get(symbol, []):
            b = {ren[r]: i for r, i in cfg.binding if r in ren}
            key = tuple(sorted(b.items()))
            if key in seen or len(b) >= len(roles) or len(b) < 2:
                continue
            seen.add(key)
            found.append((b, cfg, False, len(roles)))
    # top-down: a fold makes a new straight edge where a limb ends, so every complete
    # parse is also read with one of its Pis left out, as if that Pi were the fold
    for b, cfg, complete, n in list(found):
        if not complete:
            continue
        for role in b:
            key = tuple(sorted((r, i) for r, i in b.items() if r != role))
            if key in seen or grammar.role_kind(gtype.symbol, role) != PI:
                continue
            seen.add(key)
            found.append((dict(key), cfg, False, n))
    # a variant sees fewer parts than the type has: its missing share is the main one's
    for symbol in gtype.variants:
        found += [(cfg.roles, cfg, False, len(roles)) for cfg in configs.get(symbol, [])]
    return found


def _missing(binding: dict, values: dict, n_roles: int, gtype) -> float:
    """Return the share of the type's roles and attributes a candidate lacks.

    The mean of the two shares: a partial parse that can be checked on few attributes
    must not look cheap.
    """
    return 0.5 * ((1.0 - len(binding) / n_roles)
                  + (1.0 - len(values) / max(len(gtype.attributes), 1)))


def _attributes(gtype, prims, binding, extent) -> dict:
    point = _point_getter(prims, binding)
    values = {}
    for a in gtype.attributes:
        need = measure_roles(a.numerator) | measure_roles(a.denominator)
        if not need <= set(binding):
            continue
        den = measure(a.denominator, point, extent)
        values[a.name] = measure(a.numerator, point, extent) / den if den > 1e-9 else np.inf
    return values


def _score(gtype, values: dict, learned: dict | None, params: ParseParameters) -> float:
    """Nearest-neighbour distance (learned) plus the share of attributes out of range."""
    if not values:
        return 0.0
    names = [a.name for a in gtype.attributes if a.name in values]
    v = attribute_space([values[n] for n in names])
    if params.ranges == "learned" and learned:
        lo = attribute_space([learned["ranges"][n][0] for n in names])
        hi = attribute_space([learned["ranges"][n][1] for n in names])
        cols = [learned["attributes"].index(n) for n in names]
        samples = np.array(learned["samples"], dtype=np.float64)[:, cols]  # None -> NaN
        scale = np.asarray(learned["scale"], dtype=np.float64)[cols]
        z2 = ((samples - v) / scale) ** 2
        shared = np.isfinite(z2).sum(axis=1)
        # training configurations that were partial share only some attributes
        dist = np.where(shared > 0, np.sqrt(np.nansum(z2, axis=1) / np.maximum(shared, 1)),
                        np.inf)
        k = min(params.neighbours, len(dist))
        nearest = float(np.partition(dist, k - 1)[:k].mean())
    else:
        hand = {a.name: a.hand_range for a in gtype.attributes}
        lo = attribute_space([hand[n][0] for n in names])
        hi = attribute_space([hand[n][1] for n in names])
        nearest = 0.0
    out = (v < lo) | (v > hi)
    hard = np.array([a.hard for a in gtype.attributes if a.name in values])
    if (out & hard).any():
        return np.inf  # an inconsistent configuration is no parse
    return nearest + params.range_weight * float(out.mean())


@dataclass(frozen=True)
class _Candidate:
    cost: float
    fit: float
    gtype: object
    binding: dict
    cfg: Configuration
    complete: bool
    values: dict
    phi: float
    prims: list
    rotation: np.ndarray
    origin: np.ndarray
    primitives: PrimitiveSet


def scored_candidates(grammar: Grammar, gtypes, primitive_sets, params: ParseParameters):
    """Yield every candidate parse of every type, in every frame, with its cost.

    The candidates of :func:`_candidates` for each primitive set (one per simplification
    scale) and each frame of :func:`frame_angles`; a candidate's fit is its attribute
    score (:func:`_score`) plus the missing primitive confidence, its cost the fit plus
    the penalty for what it lacks (:func:`_missing`). Inconsistent candidates (a hard
    attribute out of range) are left out.
    """
    for ps in primitive_sets:
        for phi in frame_angles(ps.polygon, params.orientation):
            prims, rotation, origin, extent = _in_frame(ps, phi)
            configs = parse_configurations(grammar, prims,
                                           max_configurations=params.max_configurations)
            for gtype in gtypes:
                learned = grammar.learned.get(gtype.name)
                for binding, cfg, complete, n_roles in _candidates(grammar, gtype, configs):
                    values = _attributes(gtype, prims, binding, extent)
                    conf = float(np.mean([prims[i].confidence for i in binding.values()]))
                    fit = (_score(gtype, values, learned, params)
                           + params.confidence_weight * (1.0 - conf))
                    cost = fit + params.missing_weight * _missing(binding, values, n_roles,
                                                                  gtype)
                    if np.isfinite(cost):
                        yield _Candidate(cost, fit, gtype, binding, cfg, complete, values,
                                         phi, prims, rotation, origin, ps)


def parse(shape, grammar: Grammar | None = None, *, types=None,
          params: ParseParameters | None = None) -> GarmentParse:
    """Parse a flat garment's outline with an And-Or grammar.

    Parameters
    ----------
    shape : Contour, ndarray of shape (N, 2), bool mask or RGB photo
        The garment (see :func:`~garment_perception.imaging.segmentation.garment_outline`).
    grammar : Grammar, optional
        Defaults to the shipped grammar learnt from the clothing photos' train split
        (:func:`~garment_perception.grammar.train.default_grammar`).
    types : sequence of str, optional
        Only these types compete (e.g. ``["trousers", "tshirt", "longsleeve"]`` for the
        report's two-kind setting).
    params : ParseParameters, optional

    Returns
    -------
    GarmentParse
        ``type == "unknown"`` with the best partial parse (if any) when no candidate is
        cheap enough, the outline has no primitives, or no rule fits; never an exception
        for a valid outline.

    Raises
    ------
    EmptyMaskError, MultipleBlobsError, ShapeTooSmallError, BadImageError
        If ``shape`` holds no usable garment outline.
    DegenerateContourError
        If the outline encloses no area.

    Examples
    --------
    A real pair of shorts (an outline shipped with the folding prototypes):

    >>> from garment_perception.recognition import default_prototypes
    >>> protos = default_prototypes("folding")
    >>> result = parse(protos.contours[list(protos.labels).index("shorts")])
    >>> result.type, result.complete, len(result.landmarks)
    ('shorts', True, 7)
    """
    from garment_perception.grammar.train import default_grammar
    from garment_perception.imaging.segmentation import garment_outline

    params = params or ParseParameters()
    grammar = grammar or default_grammar()
    t0 = time.perf_counter()
    contour, _ = garment_outline(shape)
    contour = contour if isinstance(contour, Contour) else Contour(contour)
    sets = [extract_primitives(contour, **kw) for kw in (params.primitives, *params.scales)]
    t1 = time.perf_counter()
    gtypes = [grammar.type(t) for t in types] if types else list(grammar.types)
    if params.ranges == "learned" and any(t.name in grammar.learned for t in gtypes):
        # a type training never saw has nothing to be near: it does not compete
        gtypes = [t for t in gtypes if t.name in grammar.learned]
    best = None
    alternatives = {t.name: np.inf for t in gtypes}
    ranked = []
    for c in scored_candidates(grammar, gtypes, sets, params):
        alternatives[c.gtype.name] = min(alternatives[c.gtype.name], c.cost)
        ranked.append(c)
    ranked.sort(key=lambda c: c.cost)
    best, hidden = None, ()
    for c in ranked[: params.max_verified]:
        guess = predict_hidden(grammar, c.gtype, c.prims, c.binding, c.rotation, c.origin,
                                c.primitives.size)
        if hidden_out_of_view(guess, contour):
            best, hidden = c, guess
            break
    if best is None and ranked:  # none verified: the cheapest, without predictions
        best = ranked[0]
    ps = best.primitives if best is not None else sets[0]
    t2 = time.perf_counter()
    seconds = {"primitives": t1 - t0, "parsing": t2 - t1}
    if best is None:
        reason = ("no primitives on the outline" if not ps.primitives
                  else "no rule of the grammar fits the primitives")
        return GarmentParse("unknown", None, np.inf, np.inf, False, ps, {}, {}, None, (), {},
                            (), 0.0, alternatives, reason, seconds)
    cost, fit, gtype, binding, cfg = best.cost, best.fit, best.gtype, best.binding, best.cfg
    complete, values, phi, prims = best.complete, best.values, best.phi, best.prims
    rotation, origin = best.rotation, best.origin
    landmarks, predicted = name_landmarks(gtype, prims, binding, hidden, rotation, origin)
    limit = unknown_threshold(grammar, params)
    # what is there must fit; what is missing only ranks the candidates (a folded leg
    # is still trousers)
    known = fit <= limit
    reason = "" if known else (f"the best parse ({gtype.name}) fits at {fit:.3f} > "
                               f"{limit:.3f}")
    seconds["total"] = time.perf_counter() - t0
    return GarmentParse(gtype.name if known else "unknown", gtype.family if known else None,
                        float(cost), float(fit), complete, ps,
                        {r: ps.primitives[i] for r, i in binding.items()}, values, cfg,
                        hidden, landmarks, predicted, float(np.degrees(phi)), alternatives,
                        reason, seconds)


def unknown_threshold(grammar: Grammar, params: ParseParameters) -> float:
    """Return the fit above which a parse answers "unknown".

    ``params.max_cost`` if set, else the learned threshold (learned ranges), else 1.5.
    """
    if params.max_cost is not None:
        return float(params.max_cost)
    if params.ranges == "learned":
        return float(grammar.learned.get("max_cost", 1.5))
    return 1.5


