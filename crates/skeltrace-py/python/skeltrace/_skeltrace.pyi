"""Type stubs of the native module; the docstrings of the functions themselves (numpydoc,
with examples) are in the module, see ``help(skeltrace.skeletonize)``."""

import os
from typing import Any, Dict, List, Literal, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str
VARIANTS: List[str]
DEFAULT_VARIANT: str
INFINITE: int
ABSENT: int

_Path = Union[str, "os.PathLike[str]"]
_Spacing = Tuple[float, float, float]

class Skeleton:
    """A curvilinear skeleton, read as a graph; returned by `skeletonize`."""

    @property
    def vertices(self) -> npt.NDArray[np.float64]:
        """(N, 3) voxel-corner coordinates times the spacing."""

    @property
    def edges(self) -> npt.NDArray[np.int64]:
        """(M, 2) vertex indices."""

    @property
    def squares(self) -> npt.NDArray[np.int64]:
        """(K, 4) lowest corner (x, y, z) and normal axis of each square left."""

    @property
    def branches(self) -> List[npt.NDArray[np.int64]]:
        """Vertex indices of each branch."""

    @property
    def components(self) -> int:
        """Connected components (b0)."""

    @property
    def cycles(self) -> int:
        """Independent cycles (b1)."""

    @property
    def stats(self) -> Dict[str, Union[int, float]]:
        """Counts and mean decenterness."""

    @property
    def timings(self) -> Dict[str, float]:
        """Seconds per pipeline stage."""

    @property
    def shape(self) -> Tuple[int, int, int]:
        """Shape of the input volume."""

    @property
    def spacing(self) -> _Spacing:
        """Voxel size used for `vertices`."""

    @property
    def variant(self) -> str:
        """The variant of Alg. 2 used."""

    def to_mask(self) -> npt.NDArray[np.uint8]:
        """(X, Y, Z) uint8 volume: 1 in the voxels whose cube holds a skeleton face."""

    def to_networkx(self) -> Any:
        """A networkx.Graph, nodes with attribute ``pos``."""

    def save(self, path: _Path, volume: Optional[npt.ArrayLike] = None) -> None:
        """Write in the format of the extension (.json .obj .ply .vtk .swc .npy .png)."""

def skeletonize(
    volume: npt.ArrayLike,
    *,
    variant: Optional[str] = None,
    threshold: Optional[float] = None,
    threads: Optional[int] = None,
    spacing: Optional[Sequence[float]] = None,
) -> Skeleton:
    """The curvilinear skeleton of a 3D volume (Alg. 2)."""

def distance_l1(
    volume: npt.ArrayLike, *, threshold: Optional[float] = None
) -> npt.NDArray[np.uint16]:
    """The L1 distance map D1."""

def opening_l1(
    volume: npt.ArrayLike, *, threshold: Optional[float] = None
) -> npt.NDArray[np.uint16]:
    """The opening function Ω1."""

def collapse_dates(volume: npt.ArrayLike, *, threshold: Optional[float] = None) -> Tuple[
    npt.NDArray[np.int32],
    npt.NDArray[np.int32],
    npt.NDArray[np.int32],
]:
    """Birth, death and lifespan of every face, on the Khalimsky grid."""

def read_volume(
    path: _Path,
    *,
    threshold: Optional[float] = None,
    shape: Optional[Sequence[int]] = None,
    dtype: Optional[str] = None,
    order: Optional[str] = None,
    memory_limit: Optional[int] = None,
) -> Tuple[npt.NDArray[np.bool_], Optional[_Spacing]]:
    """A volume file's object voxels and the spacing it records."""

def render(
    scene: _Path,
    *,
    spp: Optional[int] = None,
    time: Optional[float] = None,
    seed: int = 0,
    threads: Optional[int] = None,
    defines: Optional[Mapping[str, str]] = None,
    accel: Optional[str] = None,
    lenient: bool = False,
    guiding: Literal["none", "skeleton"] = "none",
    guide_prob: Optional[float] = None,
    skeleton_strength: Optional[float] = None,
    voxels: Optional[int] = None,
    cache: bool = True,
) -> Tuple[npt.NDArray[np.float32], Dict[str, Any]]:
    """Render a Mitsuba 3 scene, plain or skeleton-guided: linear RGB (H, W, 3) and the
    sidecar's facts (``info["guiding"]``: the guide's preprocessing)."""

def compare(
    image: Union[_Path, npt.ArrayLike], reference: Union[_Path, npt.ArrayLike]
) -> Dict[str, float]:
    """mse, relmse and srgb8_mse of an image against a reference."""
