"""Type stubs of ``smcbench`` (units: m, m/s, s, V, N, Hz, V·s; ``chatter_freq`` in rad/s)."""

import os

from typing import Any, Callable, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from ._smcbench import Controller as Controller
from ._smcbench import Scenario as Scenario
from ._smcbench import chatter as chatter
from ._smcbench import controllers as controllers
from ._smcbench import design as design
from ._smcbench import metric_info as metric_info
from ._smcbench import _Identification as _Identification
from . import dask as dask

__version__: str
TRACE_COLUMNS: Tuple[str, ...]

ControllerSpec = Union[str, Callable[[float, float], float], Tuple[str, Callable[[float, float], float]]]
ParamValues = Union[Tuple[float, float, int], Sequence[Union[bool, int, float, str]], str]

class Run:
    """One run: ``metrics`` (the object of ``run --json``) and ``trace`` (trace.csv's columns:
    t [s], x [m], xdot [m/s], force [N], x_meas [m], w [m/s], sigma [m], sigma_m [m],
    u_sm [V], u [V], energy [V·s] as float64; branch str; sigma_m_updated bool; seed uint64)."""

    metrics: Dict[str, Any]
    trace: Dict[str, np.ndarray]
    seconds: float
    """The Rust engine's time for the run [s], without the call's overhead."""
    def __init__(self, metrics: Dict[str, Any], trace: Dict[str, np.ndarray], seconds: float = 0.0) -> None: ...
    def to_pandas(self) -> Any:
        """The trace as a pandas DataFrame."""
    def to_polars(self) -> Any:
        """The trace as a polars DataFrame."""

class Rows(Dict[str, np.ndarray]):
    """A sweep's rows sorted by (cell, seed): cell, seed (uint64), the swept keys (float64 or
    str), controller (str), admissible (bool), error (str), the metrics (float64, NaN where
    undefined)."""

    report: Dict[str, Any]
    def __init__(self, columns: Mapping[str, np.ndarray], report: Optional[Dict[str, Any]] = None) -> None: ...
    @property
    def nrows(self) -> int: ...
    @property
    def arrow(self) -> Any: ...
    def to_arrow(self) -> Any:
        """A pyarrow Table."""
    def to_pandas(self) -> Any:
        """A pandas DataFrame."""
    def to_polars(self) -> Any:
        """A polars DataFrame."""

def run(
    scenario: Scenario,
    controller: Optional[ControllerSpec] = None,
    seed: Optional[int] = None,
    trace: bool = True,
) -> Run:
    """One closed-loop run (``smcbench run --json``); ``controller`` a built-in name, None
    (default: the scenario's ``controller.kind``) or a Python callable
    ``f(e [m], w [m/s]) -> u [V]`` (slower); ``seed`` None (default: the scenario's seed)."""

def compare(
    scenario: Scenario,
    controllers: Sequence[ControllerSpec] = ("tsm", "es-sosmc"),
    seeds: int = 1,
    robustness: bool = True,
    threads: Optional[int] = None,
) -> Dict[str, Any]:
    """The paper's benchmark: the object of ``smcbench compare --json``."""

def param_specs(params: Union[Mapping[str, ParamValues], Iterable[str]]) -> List[str]:
    """The CLI ``--param`` specs of a params mapping."""

def sweep(
    scenario: Scenario,
    params: Union[Mapping[str, ParamValues], Iterable[str]],
    seeds: int = 1,
    out: Optional[Union[str, bytes, "os.PathLike[str]", "os.PathLike[bytes]"]] = None,
    shard: Optional[Union[Tuple[int, int], str]] = None,
    threads: Optional[int] = None,
) -> Rows:
    """A grid over scenario keys × seeds (``smcbench sweep``): rows sorted by (cell, seed);
    ``out`` gets the CLI's files and resumes."""

LogLike = Union[str, bytes, "os.PathLike[str]", Mapping[str, Any], Any]
"""A log: a CSV path, a pandas or polars DataFrame, or a mapping of column names to arrays."""

class Replay:
    """A replay: ``summary`` (the object of ``replay --json``), ``findings`` and ``logs`` (per
    log the arrays ``t`` [s], ``x`` [m], ``u_sm`` [V], ``simulation_x`` [m])."""

    summary: Dict[str, Any]
    logs: List[Dict[str, np.ndarray]]
    def __init__(self, summary: Dict[str, Any], logs: List[Dict[str, Any]]) -> None: ...
    @property
    def findings(self) -> Optional[List[Dict[str, Any]]]: ...

def replay(
    logs: Union[LogLike, Sequence[LogLike]],
    scenario: Optional[Scenario] = None,
    controllers: Optional[Sequence[str]] = None,
    columns: Optional[Mapping[str, str]] = None,
    scale: Optional[Mapping[str, float]] = None,
    log_format: Union[None, str, "os.PathLike[str]"] = None,
) -> Replay:
    """``smcbench replay`` on logs in memory or on disk (columns/scale as --columns/--scale)."""
def identify(
    logs: Union[LogLike, Sequence[LogLike]],
    mass: float,
    scenario: Optional[Scenario] = None,
    window: float = 0.1,
    fix: Sequence[str] = (),
    columns: Optional[Mapping[str, str]] = None,
    scale: Optional[Mapping[str, float]] = None,
    log_format: Union[None, str, "os.PathLike[str]"] = None,
    allow_undetermined: bool = False,
    retune_feedforward: bool = False,
    delay_search: Optional[int] = None,
) -> _Identification:
    """``smcbench identify``: ``summary``, ``fits``, ``scenario`` (by the CLI's rule), ``comments``."""
