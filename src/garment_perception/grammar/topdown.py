"""Top-down: the parts a partial parse lacks, predicted from the parts it has.

Report section 6.5: "intermediate nodes which contain sub-configurations of a cloth can
then be used to assess the possible positions of missing primitives". A hidden leg or
sleeve is the mirror image of the other one across the garment's axis when that one is
seen, else the type's mean shape placed on what is seen; either way it must lie out of
view, where the outline does not show it. Landmarks are named from the bound and the
predicted parts.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely

from garment_perception.geometry import Contour, Line
from garment_perception.geometry.contour import polygon_region
from garment_perception.geometry.transforms import apply_transform, fit_similarity

__all__ = ["HiddenPart", "predict_hidden", "hidden_out_of_view", "name_landmarks"]


@dataclass(frozen=True)
class HiddenPart:
    """A role a partial parse lacks, predicted top-down.

    Attributes
    ----------
    role : str
    points : dict
        Point name (e.g. ``"left_hem.left"``) -> ``(x, y)`` in the image.
    uncertainty : float
        One standard deviation of the prediction, pixels (from the spread of the
        training configurations around the type's mean shape).
    """

    role: str
    points: dict
    uncertainty: float

    def to_dict(self) -> dict:
        """Return the prediction as plain lists and dicts (JSON-ready)."""
        return {"role": self.role,
                "points": {k: [round(float(v[0]), 2), round(float(v[1]), 2)]
                           for k, v in self.points.items()},
                "uncertainty_px": round(float(self.uncertainty), 2)}


def _point_getter(prims, binding):
    def point(name: str):
        role, _, which = name.partition(".")
        return prims[binding[role]].point(which or None)
    return point


def hidden_out_of_view(hidden: tuple, contour: Contour) -> bool:
    """Top-down check: a hidden part must lie where the outline does not show it.

    A folded or tucked limb would, unfolded, reach beyond the visible outline; a
    prediction whose centre falls well inside it (more than a tenth of the part's own
    size from the border) contradicts what the camera sees there.
    """
    if not hidden:
        return True
    region = polygon_region(contour.points)
    border = shapely.LinearRing(contour.points)
    for part in hidden:
        pts = np.array(list(part.points.values()))
        centre = shapely.Point(*pts.mean(axis=0))
        reach = max(float(np.hypot(*np.ptp(pts, axis=0))), 1.0)
        if region.contains(centre) and border.distance(centre) > 0.1 * reach:
            return False
    return True


def _to_image(q, rotation, origin):
    return np.asarray(q) @ rotation + origin


def predict_hidden(grammar, gtype, prims, binding, rotation, origin, size) -> tuple:
    """Top-down: the roles a partial parse lacks, from the roles it has.

    A role whose mirror partner is bound is the partner reflected across the garment's
    axis (when the axis roles are bound): garments lie roughly symmetric. Otherwise the
    type's mean shape is placed on the bound roles by a similarity fit. The uncertainty
    is the spread of the training configurations around the mean shape at those points.
    """
    learned = grammar.learned.get(gtype.name)
    roles = grammar.roles(gtype.symbol)
    missing = [r for r in roles if r not in binding]
    if not missing or not learned or "mean_shape" not in learned \
            or not set(binding) <= set(roles):  # a variant: its own roles, no mean shape
        return ()
    names = learned["points"]
    mean = np.asarray(learned["mean_shape"], dtype=np.float64)
    std = np.asarray(learned["shape_std"], dtype=np.float64)
    point = _point_getter(prims, binding)
    have = [k for k, n in enumerate(names) if n.split(".")[0] in binding]
    if len(have) < 2:
        return ()
    observed = np.array([point(names[k]) for k in have])
    matrix, _ = fit_similarity(mean[have], observed)
    scale = float(np.sqrt(abs(np.linalg.det(matrix[:, :2]))))
    axis = _symmetry_axis(gtype, point, binding)
    partner = {a: b for a, b in gtype.mirror} | {b: a for a, b in gtype.mirror}
    out = []
    for role in missing:
        ks = [k for k, n in enumerate(names) if n.split(".")[0] == role]
        q = apply_transform(matrix, mean[ks])
        other = partner.get(role)
        if axis is not None and other in binding:
            # the partner's corners, mirrored: its left corner becomes this role's right
            mirrored = {n.replace(other, role): axis.reflect(point(n))[0]
                        for n in (other + ".left", other + ".right", other)
                        if n != other or len(prims[binding[other]].corners) == 1}
            swap = {".left": ".right", ".right": ".left"}
            q = np.array([mirrored.get(_swapped(names[k], swap), q[j])
                          for j, k in enumerate(ks)])
        pts = {names[k]: _to_image(q[j], rotation, origin) for j, k in enumerate(ks)}
        out.append(HiddenPart(role, pts, float(np.mean(std[ks]) * scale)))
    return tuple(out)


def _swapped(name: str, swap: dict) -> str:
    for a, b in swap.items():
        if name.endswith(a):
            return name[: -len(a)] + b
    return name


def _symmetry_axis(gtype, point, binding):
    """Return the garment's axis through the mean points of ``gtype.axis`` (or None)."""
    if not gtype.axis or not all(r in binding for group in gtype.axis for r in group):
        return None
    a, b = (np.mean([point(r) for r in group], axis=0) for group in gtype.axis[:2])
    if np.hypot(*(b - a)) < 1e-9:
        return None
    return Line.through(a, b)


def name_landmarks(gtype, prims, binding, hidden, rotation, origin):
    """Name a parse's landmarks (the type's CTU names) from bound and predicted parts.

    Returns
    -------
    landmarks : dict
        Name -> ``(x, y)`` in the image.
    predicted : tuple of str
        The names that come from hidden parts.
    """
    point = _point_getter(prims, binding)
    guessed = {}
    for h in hidden:
        guessed.update(h.points)
    found, predicted = {}, []
    for name, label in gtype.landmarks:
        role = name.split(".")[0]
        if role in binding:
            found[label] = _to_image(point(name), rotation, origin)
        elif name in guessed:
            found[label] = guessed[name]
            predicted.append(label)
        elif role + ".left" in guessed:  # inner/outer of a predicted Pi: by the centroid
            pair = [guessed[role + ".left"], guessed[role + ".right"]]
            far = int(np.hypot(*(pair[1] - origin)) > np.hypot(*(pair[0] - origin)))
            found[label] = pair[far if name.endswith(".outer") else 1 - far]
            predicted.append(label)
    return found, tuple(predicted)
