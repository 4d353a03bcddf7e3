"""The exception hierarchy: every error the library raises on bad input.

All derive from :class:`GarmentPerceptionError`, so a caller (or the CLI) can catch the
library's own failures in one place and let real bugs propagate.
"""

__all__ = [
    "GarmentPerceptionError",
    "BadImageError",
    "EmptyMaskError",
    "FullMaskError",
    "MultipleBlobsError",
    "ShapeTooSmallError",
    "DegenerateContourError",
    "InvalidDepthError",
    "DatasetError",
    "TowelTopologyError",
    "MissingDependencyError",
    "SimulationError",
]


class GarmentPerceptionError(Exception):
    """Base class of every error raised by garment-perception on bad input."""


class BadImageError(GarmentPerceptionError, ValueError):
    """An image file cannot be read, or an array is not an image of a usable kind."""


class EmptyMaskError(GarmentPerceptionError, ValueError):
    """A mask has no foreground pixel."""


class FullMaskError(GarmentPerceptionError, ValueError):
    """A mask has no background pixel, so no outline can be found."""


class MultipleBlobsError(GarmentPerceptionError, ValueError):
    """A mask has several comparable components and the caller asked for exactly one."""


class ShapeTooSmallError(GarmentPerceptionError, ValueError):
    """A shape is too small (in pixels, points or area) to describe reliably."""


class DegenerateContourError(GarmentPerceptionError, ValueError):
    """A contour has too few distinct points, zero area or zero length."""


class InvalidDepthError(GarmentPerceptionError, ValueError):
    """A depth image has the wrong dtype or no valid measurement."""


class DatasetError(GarmentPerceptionError, ValueError):
    """A dataset folder or its ``manifest.csv`` is missing or malformed."""


class TowelTopologyError(GarmentPerceptionError, ValueError):
    """A hanging towel's edges cannot be read as a towel.

    For example no edge reaches the grasp point, or nothing hangs below it.
    """


class MissingDependencyError(GarmentPerceptionError, ImportError):
    """An optional extra (for example the physics engine, ``[sim]``) is not installed."""


class SimulationError(GarmentPerceptionError, RuntimeError):
    """A physics simulation failed its sanity checks (exploded, stretched, did not settle)."""
