"""Type stubs of the skelfix._skelfix extension module (python/src/*.rs)."""

import os
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

_Path = Union[str, "os.PathLike[str]"]
_JointMap = Union[str, "os.PathLike[str]", Mapping[str, str]]

DEFAULT_METHOD: str
"""The method `refine` runs when none is named (as the CLI's `refine`)."""
WORKING_RATE_HZ: float
"""The frame rate every method works at (Hz)."""
JOINTS: List[str]
"""The 25 Kinect v2 joint names in SDK order (SpineBase = 0 ... ThumbRight = 24)."""
__version__: str

class SkelfixError(ValueError):
    """An input skelfix cannot use; the message names the value and where."""

class Recording:
    """A skeleton recording: frame times (s) and Kinect v2 joints (m)."""

    @staticmethod
    def from_arrays(
        times: npt.ArrayLike,
        positions: npt.ArrayLike,
        states: Optional[npt.ArrayLike] = None,
        joints: Optional[Sequence[str]] = None,
        joint_map: Optional[_JointMap] = None,
    ) -> "Recording":
        """times (T,) s; positions (T, J, 3) m, NaN where not tracked; states (T, J) 0/1/2;
        joints: J source names (default the 25 Kinect v2 names); joint_map: built-in id, JSON
        map file or {source: Kinect v2 name}."""
    @staticmethod
    def from_mediapipe(
        times: npt.ArrayLike,
        landmarks: npt.ArrayLike,
        visibility: Optional[npt.ArrayLike] = None,
    ) -> "Recording":
        """MediaPipe Pose world landmarks (T, 33, 3), MediaPipe order and directions;
        visibility (T, 33) in [0, 1]."""
    @property
    def times(self) -> npt.NDArray[np.float64]:
        """(T,) seconds, read-only."""
    @property
    def positions(self) -> npt.NDArray[np.float64]:
        """(T, J, 3) metres in the order of `joints`, NaN where not tracked, read-only."""
    @property
    def states(self) -> npt.NDArray[np.uint8]:
        """(T, J) 0 not tracked, 1 inferred, 2 tracked, read-only."""
    @property
    def joints(self) -> List[str]:
        """The Kinect v2 joints the source carries, in SDK order."""
    @property
    def rate_hz(self) -> Optional[float]:
        """Frame rate from the median frame interval, Hz."""
    @property
    def format(self) -> str: ...
    @property
    def joint_set(self) -> str: ...
    def __len__(self) -> int: ...
    def __eq__(self, other: object) -> bool: ...

class Refiner:
    """One method, built once, for live loops (`step`) and batches (`refine`)."""

    def __init__(
        self,
        method: Optional[str] = None,
        model: Optional[_Path] = None,
        joints: Optional[Sequence[str]] = None,
    ) -> None: ...
    @property
    def method(self) -> str: ...
    @property
    def joints(self) -> List[str]: ...
    def reset(self) -> None:
        """Forget all state."""
    def step(
        self,
        positions: npt.ArrayLike,
        states: Optional[npt.ArrayLike] = None,
        time: Optional[float] = None,
    ) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.uint8]]:
        """One frame: positions (J, 3) m, states (J,); time s (default previous + 1/30).
        Returns (positions (J, 3), states (J,)), NaN where not tracked."""
    def refine(self, recording: Recording) -> Recording:
        """A whole recording from a reset state, as the CLI's `refine`."""

def read(
    path: _Path,
    format: Optional[str] = None,
    joint_map: Optional[_JointMap] = None,
    frame_rate_hz: Optional[float] = None,
    body_id: Optional[int] = None,
) -> Recording:
    """Reads any supported format (`formats()`), detected unless `format` names one."""

def write(recording: Recording, path: _Path) -> None:
    """Writes .csv (canonical), .jsonl or .trc, atomically."""

def refine(
    recording: Recording, method: Optional[str] = None, model: Optional[_Path] = None
) -> Recording:
    """Refines as the CLI's `refine` (default method, shipped model, input frame times)."""

def evaluate(
    estimate: Recording, reference: Recording, raw: Optional[Recording] = None
) -> Dict[str, Any]:
    """APE, AJE, acceleration error, bone CV, PCK, per-joint and worst-frame errors."""

def naturalness(raw: Recording, refined: Recording) -> Dict[str, Any]:
    """Jerk, bone-length CV and still-joint added motion of `refined` against `raw`."""

def methods() -> List[Dict[str, Any]]:
    """The method registry, as `skelfix methods --json`."""

def formats() -> List[str]:
    """Format ids `read` accepts."""
