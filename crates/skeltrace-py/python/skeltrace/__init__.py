"""Curvilinear skeletons of 3D voxel shapes, and a path tracer for Mitsuba 3 scenes.

The skeletons are those of J. Chaussard, L. Noël, V. Biri, M. Couprie, *A 3D curvilinear
skeletonization algorithm with application to path tracing*, DGCI 2013: a directional
parallel collapse of the volume's cubical complex (Alg. 1), filtered by the lifespan of its
faces against their decenterness (Alg. 2). No parameter; the result has exactly the
topology of the input.

Functions
---------
skeletonize
    The curvilinear skeleton of a 3D array, as a `Skeleton` (a graph).
distance_l1, opening_l1
    The maps of Sec. 4.2: L1 distance D1 and opening function Ω1.
collapse_dates
    Birth, death and lifespan of every face in the free collapse (Def. 7-9).
read_volume
    The command line's volume formats (``.npy``, ``.nii``, ``.tif``, ``.nrrd``, ...).
render, compare
    Render a Mitsuba 3 scene to a linear RGB array; error metrics between images.

Examples
--------
>>> import numpy as np, skeltrace
>>> x, y, z = np.ogrid[:40, :40, :16]
>>> torus = (np.hypot(x - 19.5, y - 19.5) - 12) ** 2 + (z - 7.5) ** 2 < 25
>>> s = skeltrace.skeletonize(torus)
>>> s.components, s.cycles
(1, 1)
"""

from ._skeltrace import (
    ABSENT,
    DEFAULT_VARIANT,
    INFINITE,
    VARIANTS,
    Skeleton,
    __version__,
    collapse_dates,
    compare,
    distance_l1,
    opening_l1,
    read_volume,
    render,
    skeletonize,
)

__all__ = [
    "ABSENT",
    "DEFAULT_VARIANT",
    "INFINITE",
    "VARIANTS",
    "Skeleton",
    "__version__",
    "collapse_dates",
    "compare",
    "distance_l1",
    "opening_l1",
    "read_volume",
    "render",
    "skeletonize",
]
