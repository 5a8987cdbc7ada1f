"""Type stubs of the extension module (the Rust crates behind ``sparse_btf``)."""

import os
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

PathLike = Union[str, "os.PathLike[str]"]
#: ``callback(task, done, total)``; ``total`` is 0 when unknown.
ProgressCallback = Callable[[str, int, int], Any]
#: A sampling name (``"dome151"``, ``"ubo81"``, ``"hemi3x8"``) or ``[n, 2]`` θ, φ in degrees.
SamplingLike = Union[str, npt.ArrayLike]

class Btf:
    """A BTF: a read-only float32 ``data[channel, y, x, view, light]`` and its samplings."""

    @staticmethod
    def from_numpy(data: npt.ArrayLike, lights: SamplingLike, views: SamplingLike) -> "Btf": ...
    @property
    def data(self) -> npt.NDArray[np.float32]: ...
    @property
    def lights(self) -> npt.NDArray[np.float64]: ...
    @property
    def views(self) -> npt.NDArray[np.float64]: ...
    @property
    def samplings(self) -> Tuple[str, str]: ...
    @property
    def width(self) -> int: ...
    @property
    def height(self) -> int: ...
    @property
    def channels(self) -> List[str]: ...
    @property
    def shape(self) -> Tuple[int, int, int, int, int]: ...
    def abrdf(self, x: int, y: int) -> npt.NDArray[np.float32]: ...
    def texture(self, light: int, view: int) -> npt.NDArray[np.float32]: ...
    def write(
        self,
        path: PathLike,
        format: Optional[str] = None,
        *,
        components: Optional[int] = None,
        progress: Optional[ProgressCallback] = None,
    ) -> None: ...

class Model:
    """A cluster model: an orthonormal basis per colour-model-11 channel."""

    @staticmethod
    def load(path: PathLike) -> "Model": ...
    def save(self, path: PathLike) -> None: ...
    def basis(self, channel: Union[int, str]) -> npt.NDArray[np.float32]: ...
    def singular_values(self, channel: Union[int, str]) -> npt.NDArray[np.float32]: ...
    @property
    def kind(self) -> str: ...
    @property
    def patch(self) -> int: ...
    @property
    def components(self) -> Tuple[int, int, int]: ...
    @property
    def lights(self) -> npt.NDArray[np.float64]: ...
    @property
    def views(self) -> npt.NDArray[np.float64]: ...
    @property
    def materials(self) -> List[str]: ...
    @property
    def value_range(self) -> Optional[List[Tuple[float, float]]]: ...
    @property
    def path(self) -> Optional[str]: ...

class SampleSet:
    """The (light, view) index pairs to measure, with their strategy and κ."""

    @staticmethod
    def load(path: PathLike) -> "SampleSet": ...
    def save(self, path: PathLike) -> None: ...
    @property
    def pairs(self) -> npt.NDArray[np.int64]: ...
    @property
    def kappa(self) -> float: ...
    @property
    def strategy(self) -> str: ...
    @property
    def seed(self) -> int: ...
    @property
    def cost(self) -> Dict[str, int]: ...
    @property
    def path(self) -> Optional[str]: ...
    def __len__(self) -> int: ...

def read(
    path: PathLike,
    crop: Optional[Tuple[int, int, int, int]] = None,
    components: Optional[int] = None,
    *,
    progress: Optional[ProgressCallback] = None,
) -> Btf: ...
def synth(
    cls: str,
    index: int,
    size: int,
    sampling: SamplingLike = "dome151",
    seed: int = 0,
    *,
    subsamples: int = 2,
    progress: Optional[ProgressCallback] = None,
) -> Btf: ...
def fit(
    materials: Union[str, PathLike, Btf, Sequence[Union[Btf, PathLike]]],
    kind: str = "abtf",
    patch: int = 3,
    components: Union[int, Tuple[int, int, int]] = (200, 100, 100),
    keep: int = 2048,
    seed: int = 0,
    progress: Optional[ProgressCallback] = None,
    *,
    size: int = 32,
    sampling: SamplingLike = "dome151",
    members: Optional[Sequence[int]] = None,
    fitter: str = "randomized",
    mean: bool = False,
    checkpoints: Optional[PathLike] = None,
) -> Model: ...
def sample(
    model: Model,
    strategy: str = "alg1",
    budget: int = 1369,
    seed: int = 0,
    *,
    lights: Optional[int] = None,
    views: Optional[int] = None,
    steps: Optional[int] = None,
    patience: Optional[int] = None,
    channel: str = "log_y",
    progress: Optional[ProgressCallback] = None,
) -> SampleSet: ...
def measure(
    btf: Union[Btf, PathLike],
    samples: Union[SampleSet, PathLike],
    noise: Optional[Tuple[float, float]] = None,
    seed: int = 0,
    *,
    progress: Optional[ProgressCallback] = None,
) -> npt.NDArray[np.float32]: ...
def reconstruct(
    model: Model,
    samples: Union[SampleSet, PathLike],
    images: Union[npt.ArrayLike, PathLike],
    ridge: Union[None, str, float] = None,
    *,
    seed: int = 0,
    raw: bool = False,
    tolerance: float = 2.0,
    progress: Optional[ProgressCallback] = None,
) -> Btf: ...
def evaluate(
    model: Model,
    samples: Union[SampleSet, PathLike],
    truth: Union[Btf, PathLike],
    ridge: Union[None, str, float] = None,
    noise: Optional[Tuple[float, float]] = None,
    seed: int = 0,
    raw: bool = False,
    *,
    progress: Optional[ProgressCallback] = None,
) -> Dict[str, Any]: ...
