# Type stubs of the extension module popengine (python/*.cpp); tests/python/test_stubs.py holds them to the
# module's names. Results are dicts of NumPy arrays: help(popengine.ga) and help(popengine.Engine) list the keys.
import os
from typing import Any, Callable, Mapping, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

_Path = Union[str, os.PathLike[str]]
_Names = Union[str, Sequence[str]]

class ResourceError(MemoryError): ...
class DeviceError(RuntimeError): ...

class Problem:
    """What an Engine optimises: popengine.walk(...) or popengine.problem(name, genes[, cost=..., gene_range=...])."""
    @property
    def name(self) -> str: ...
    @property
    def source(self) -> Optional[str]: ...
    @property
    def reference(self) -> Optional[dict[str, Any]]: ...
    @property
    def genes(self) -> Optional[int]: ...
    @property
    def gene_range(self) -> Optional[float]: ...
    @property
    def optimum(self) -> Optional[float]: ...

def walk(reference: Optional[Mapping[str, Any]] = None, *, bvh: Optional[_Path] = ..., reference_csv: Optional[_Path] = ...,
         channels: Optional[_Names] = ..., cycle_start: Optional[float] = ..., cycle_end: Optional[float] = ...,
         frames: Optional[int] = ..., up: Optional[str] = ...) -> Problem:
    """The walk, from reference arrays (channels, start (T,), values (F, T)) or loaded as the CLI loads a BVH/CSV."""

def problem(name: str, genes: int = 30, *,
            cost: Optional[Callable[[npt.NDArray[np.float32]], npt.ArrayLike]] = None,
            gene_range: Optional[float] = None) -> Problem:
    """A built-in benchmark (sphere, rastrigin, rosenbrock or ackley), or with cost a problem of your own named
    `name`: cost takes an (n, G) float32 array of chromosomes and returns their n costs."""

class Backend:
    """Where the kernels run, for any number of runs: 'cpu', 'vulkan' or 'auto'."""
    def __init__(self, kind: str = "auto", device: Optional[int] = None, threads: int = 0) -> None: ...
    @property
    def name(self) -> str: ...
    @property
    def device(self) -> str: ...
    @property
    def notice(self) -> str: ...

class Engine:
    """The GA on a problem, stepped generation by generation; keywords are ga::Config's fields."""
    def __init__(self, backend: Backend, problem: Problem, *, population: int = 320, keep: float = 0.5,
                 oversample: int = 2, pairing: _Names = "random", mating: _Names = "blend",
                 blend_rate: Optional[float] = None, mutation_rate: float = 0.05, tournament_size: int = 2,
                 acceptable_cost: float = ..., max_generations: int = 100, trials: int = 1, seed: int = 1,
                 layout: str = "clustered", chaining: str = "original", cost: str = "mae",
                 follow_motion_error: bool = False, islands: int = 1, topology: str = "ring",
                 replacement: str = "worst", migration_period: int = 10, migrants: int = 1,
                 checkpoint: Optional[_Path] = None, checkpoint_every: int = 10, resume: Optional[_Path] = None) -> None: ...
    def step(self) -> None: ...
    def run(self, progress: Optional[Callable[[int], Any]] = None) -> dict[str, Any]: ...
    @property
    def done(self) -> bool: ...
    @property
    def generation(self) -> int: ...
    @property
    def running(self) -> int: ...
    @property
    def populations(self) -> int: ...
    def population(self, index: int) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.float32]]: ...
    def result(self) -> dict[str, Any]: ...
    def checkpoint(self, path: _Path) -> None: ...
    @property
    def backend(self) -> Backend: ...
    @property
    def problem(self) -> Problem: ...

def ga(**flags: Any) -> dict[str, Any]:
    """`popengine ga` with its flags as keywords (dashes as underscores)."""

def learn(out: _Path = "results", **flags: Any) -> dict[str, Any]:
    """The main job, `popengine learn --out OUT`; returns its summary.json."""

def validation_messages() -> int: ...
