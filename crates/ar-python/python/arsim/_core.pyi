"""Type stubs of the compiled module ``arsim._core`` (private: use the functions of ``arsim``).

A config is passed tagged: ``kind`` is ``"path"`` (a TOML file), ``"json"`` (the JSON text of
a dict of sections) or ``"toml"`` (the text of a TOML file). The run functions return a dict
of arrays that ``arsim._dataset.to_dataset`` turns into a Dataset.
"""

from typing import Any, Callable, Dict, List, Optional, TypedDict

import numpy as np
import numpy.typing as npt

__version__: str

Array = npt.NDArray[np.float64]

class Profile(TypedDict, total=False):
    mean: Array
    mean_err: Array
    var: Array
    var_err: Array
    theory_mean: Array
    theory_var: Array
    cov: Array
    theory_cov: Array
    lag: List[Array]
    theory_lag: List[Array]

class Outputs(TypedDict, total=False):
    x: Array
    region: List[str]
    lags: List[int]
    density: Profile
    velocity: Profile
    summary: str

def validate(
    kind: str,
    config: str,
    *,
    seed: Optional[int] = None,
    steps: Optional[int] = None,
    replicas: Optional[str] = None,
) -> None: ...
def run(
    kind: str,
    config: str,
    *,
    seed: Optional[int] = None,
    steps: Optional[int] = None,
    replicas: Optional[str] = None,
    threads: int = 0,
    progress: Optional[Callable[[int, int], Any]] = None,
) -> Outputs: ...
def run_shard(
    kind: str,
    config: str,
    *,
    start: int,
    end: int,
    seed: Optional[int] = None,
    steps: Optional[int] = None,
    threads: int = 0,
    progress: Optional[Callable[[int, int], Any]] = None,
) -> bytes: ...
def merge(shards: List[bytes]) -> Outputs: ...
def theory(kind: str, config: str) -> Outputs: ...
def check(kind: str, config: str) -> Dict[str, Any]: ...
