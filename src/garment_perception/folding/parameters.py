"""The thresholds of fold detection, in one documented place."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["FoldParameters"]


@dataclass(frozen=True)
class FoldParameters:
    """Every threshold of :func:`detect_fold`, with the defaults it uses.

    The defaults were chosen on the project's synthetic garment outlines
    (:mod:`garment_perception.datasets.synthetic`), not on the benchmark's photos.

    Attributes
    ----------
    samples : int, default 120
        Sample points of a prototype (the report: "roughly 120"); the folded outline is
        sampled at the same spacing.
    side_tolerance : float, default 0.6
        Douglas-Peucker tolerance, in spacings, of the polygon whose sides are the
        candidate axes.
    phases : int, default 2
        Samplings of each prototype, shifted by ``1 / phases`` of the spacing, that
        partial matching tries (see :func:`~garment_perception.shape.partial_matches`).
    min_side : int, default 4
        Fewest samples of a candidate side.
    max_match_cost : float, default 0.12
        Largest mean angle difference (radians) of a partial match.
    max_step_cost : float, default 0.15
        Largest mean angle difference of the row and column each point adds to a
        partial match: a match stops at the first point that does not belong.
    min_match_length : int, default 8
        Fewest samples of a partial match.
    max_rms : float, default 1.5
        Largest RMS residual (in spacings) of a fragment's similarity fit.
    side_margin : int, default 3
        Samples at each end of a side a fragment may share with it
        (:func:`~garment_perception.folding.axis_hypotheses`).
    min_fit : int, default 8
        Fewest points of a fragment left to place a side it runs onto.
    min_bend : float, default 0.25
        Fragments straighter than this RMS distance from a line (in spacings) are skipped.
    erosion : float, default 0.5
        How far (in spacings) the prototype is shrunk before mapped sides are tested
        against it.
    theta_tolerance : float, default 2 degrees
        Hypotheses closer in angle than this (and in rho, below) are merged.
    rho_tolerance : float, default 0.015
        ... and in distance, relative to the prototype's major axis.
    min_support : float, default 0.02
        Smallest summed confidence of a merged hypothesis.
    max_hypotheses : int, default 8
        Merged hypotheses per prototype that reach verification.
    verify_points : int, default 100
        Sample points of the IDSC verification.
    max_cost : float, default 0.3
        Largest verification cost (IDSC + DP, mean per point) of a verified fold.
    flaps : {"smaller", "both"}, default "smaller"
        Which part of the prototype a hypothesis lays over in verification: the smaller
        one, or each in turn.
    mirror : bool, default False
        Let verification match the mirror image.
    area_ratios : tuple of float, default ()
        Empty: the folded outline and the prototypes share units. Otherwise the units are
        unknown and the folded outline is tried at each of these shares of a prototype's
        area (a single fold hides between none and half of it), e.g. ``(0.55, 0.7,
        0.85)``; each share costs one more round of partial matching.

    Notes
    -----
    An outline alone cannot tell a garment folded one way from its mirror image folded
    the other way: folding the larger part over gives the mirror image (across the axis)
    of folding the smaller part, and a garment lying face down is the mirror image of one
    lying face up. For a left-right symmetric garment the two explanations have the same
    outline up to a rotation, with the fold on opposite sides of the prototype. The
    defaults assume the garment lies as its prototype does (face up) with the smaller part
    laid over, which makes the answer unique; ``flaps="both", mirror=True`` drops the
    assumptions and reports the ambiguity as near-equal alternatives. Depth tells which
    part is on top (:func:`~garment_perception.folding.unfolding_move`).
    """

    samples: int = 120
    side_tolerance: float = 0.6
    phases: int = 2
    min_side: int = 4
    max_match_cost: float = 0.12
    max_step_cost: float = 0.15
    min_match_length: int = 8
    max_rms: float = 1.5
    side_margin: int = 3
    min_fit: int = 8
    min_bend: float = 0.25
    erosion: float = 0.5
    theta_tolerance: float = float(np.radians(2.0))
    rho_tolerance: float = 0.015
    min_support: float = 0.02
    max_hypotheses: int = 8
    verify_points: int = 100
    max_cost: float = 0.3
    flaps: str = "smaller"
    mirror: bool = False
    area_ratios: tuple = ()
