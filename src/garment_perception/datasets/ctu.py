"""Annotations of the CTU CloPeMa garment dataset (Wagner & Krejcova 2013).

Each image has a YAML file: the garment's ``type``, ``shape`` (flat, wrinkled, folded),
``facing``, and ``poly_c``, a polygon in the colour image's pixels whose vertices are
named in ``node_names`` (landmarks such as ``left-leg-outer`` or ``crotch``; the ends of a
fold line share a name such as ``fold_1``). The dataset is for research and education
only: read it from where it lies, never copy it.

Points are ``(x, y)`` in pixels of the colour image, origin top-left, y down.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from garment_perception.errors import DatasetError
from garment_perception.geometry import Line

__all__ = ["CtuAnnotation", "read_ctu_annotation"]


@dataclass(frozen=True, eq=False)
class CtuAnnotation:
    """One CTU annotation.

    Attributes
    ----------
    type, shape, facing : str
        As written in the file (``pants``, ``folded``, ``front``, ...).
    polygon : ndarray of shape (N, 2), float64
        The annotated polygon, ``(x, y)`` in colour-image pixels.
    names : tuple of str
        The name of each vertex.
    rgb, depth : str
        File names of the colour and depth images.
    """

    type: str
    shape: str
    facing: str
    polygon: np.ndarray
    names: tuple
    rgb: str
    depth: str

    @property
    def fold_lines(self) -> dict:
        """Dict of str to (Line, ndarray (2, 2)): each ``fold_*`` pair of vertices as a line.

        The annotation marks where a fold line meets the outline by two vertices of the
        same ``fold_k`` name.
        """
        out = {}
        for name in dict.fromkeys(n for n in self.names if n.startswith("fold")):
            idx = [i for i, n in enumerate(self.names) if n == name]
            if len(idx) == 2:
                ends = self.polygon[idx]
                out[name] = (Line.through(*ends), ends)
        return out

    def landmarks(self) -> dict:
        """Return the named vertices (fold ends left out) as a dict of str to (2,) arrays."""
        return {n: self.polygon[i] for i, n in enumerate(self.names)
                if not n.startswith("fold")}


def read_ctu_annotation(path) -> CtuAnnotation:
    """Read one CTU CloPeMa annotation file.

    Parameters
    ----------
    path : path-like
        The ``cloA*.yaml`` file.

    Returns
    -------
    CtuAnnotation

    Raises
    ------
    DatasetError
        If the file is missing, is not YAML, or lacks the polygon or its names.
    """
    path = Path(path)
    try:
        doc = yaml.safe_load(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise DatasetError(f"{path}: cannot read the annotation ({exc.strerror})") from None
    except yaml.YAMLError as exc:
        raise DatasetError(f"{path}: not a YAML annotation ({exc})") from None
    if not isinstance(doc, dict) or "poly_c" not in doc or "node_names" not in doc:
        raise DatasetError(f"{path}: no 'poly_c' polygon with 'node_names'")
    polygon = np.asarray(doc["poly_c"], dtype=np.float64).reshape(-1, 2)
    # names come as one-element lists: [[left-leg-outer], [crotch], ...]
    names = tuple(str(n[0] if isinstance(n, list) else n) for n in doc["node_names"])
    if len(names) != len(polygon):
        raise DatasetError(f"{path}: {len(polygon)} polygon vertices but {len(names)} names")
    return CtuAnnotation(str(doc.get("type", "")), str(doc.get("shape", "")),
                         str(doc.get("facing", "")), polygon, names,
                         str(doc.get("path_c", "")), str(doc.get("path_d", "")))
