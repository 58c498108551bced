"""Type stubs of the extension module (see ``smcbench`` for the documented API)."""
import os

from typing import Any, Callable, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple, Union, final

import numpy as np

from .summaries import IdentifySummary

__all__ = [
    "Controller", "Scenario", "ScenarioError", "TRACE_COLUMNS", "_Identification", "__version__",
    "chatter", "check_plant", "compare", "controllers", "design", "identify", "metric_info", "param_specs",
    "replay", "run", "sweep", "sweep_runs",
]
__version__: str
TRACE_COLUMNS: List[str]

_ControllerSpec = Union[str, Callable[[float, float], float], Tuple[str, Callable[[float, float], float]]]

class ScenarioError(ValueError):
    """A scenario value rejected: ``str()`` is the CLI's message."""

    key: Optional[str]
    value: Optional[str]
    allowed: Optional[str]
    origin: Optional[str]
    line: Optional[int]

@final
class Scenario:
    """A scenario in SI units (m, s, V, N, Hz): plant, disturbance, sensor, estimator,
    surface, controller, metric and integrator settings (docs/model.md §11)."""

    def __init__(self) -> None:
        """The paper's experiment, like ``Scenario.default()``."""
    @staticmethod
    def default() -> "Scenario":
        """The paper's experiment (Sec. IV): the embedded default scenario."""
    @staticmethod
    def from_toml(path: Union[str, bytes, "os.PathLike[str]", "os.PathLike[bytes]"]) -> "Scenario":
        """A TOML scenario file (absent keys take the defaults) or a ``summary.json``.
        Raises ValueError (file, line, key, value, allowed range) or OSError; ValueError for
        the summary of a custom (Python) controller, which the file cannot restore."""
    @staticmethod
    def from_dict(d: Dict[str, Any]) -> "Scenario":
        """A (possibly partial) dict in the layout of ``to_dict()`` (or a summary). A
        non-finite float raises ValueError naming its key; numpy scalars are taken as
        numbers; a custom controller's summary is refused (ValueError)."""
    def to_dict(self) -> Dict[str, Any]:
        """Every key as a nested dict (sections are dicts); the seed an int.
        ``Scenario.from_dict`` of it gives this scenario back."""
    def to_toml(self) -> str:
        """TOML in the layout of the default file with its unit comments."""
    def set(self, key: str, value: Union[bool, int, float, str]) -> None:
        """Sets ``"section.key"`` (the keys of ``--set``) in place and returns None, as
        ``list.sort``: use ``replace`` for a changed copy. Unknown keys and wrong types raise
        ValueError now (the scenario stays as it was), ranges at ``validate()``. Integers are
        taken as integers (numpy integers too); ``seed`` in 0 ..= 2⁶⁴−1."""
    def replace(
        self, changes: Optional[Mapping[str, Union[bool, int, float, str]]] = None, /,
        **keys: Union[bool, int, float, str],
    ) -> "Scenario":
        """A copy with ``changes`` (``{"controller.beta1": 0.7}``) and the top-level keyword
        keys (``duration=0.5``, ``seed=3``, ``name="mine"``) set; this scenario is left as
        it is. All or nothing: a refused key raises ValueError (TypeError for a key that is
        not a str)."""
    def get(self, key: str) -> Any:
        """The value of ``"section.key"`` or ``"key"`` (``"seed"``: always an int)."""
    def validate(self) -> "Scenario":
        """Checks every value; raises ValueError with the CLI's message; returns self."""
    def copy(self) -> "Scenario":
        """An independent copy."""
    def __copy__(self) -> "Scenario": ...
    def __deepcopy__(self, _memo: Any) -> "Scenario": ...
    def __eq__(self, value: object, /) -> bool: ...

@final
class Controller:
    """A built-in controller with the scenario's velocity estimator, for your own loops."""

    kind: str
    """The kind's name, e.g. ``"es-sosmc"``."""
    amplitude: float
    """The output bound U [V]."""

    def __new__(cls, kind: str = "es-sosmc", scenario: Optional[Scenario] = None) -> "Controller":
        """The kind's law with the scenario's controller, surface and estimator sections."""
    def update(self, e: float) -> Dict[str, Any]:
        """One sample of the measured error e = x_meas − x_r [m]: ``u_sm`` [V], ``sigma`` [m],
        ``w`` [m/s], ``sigma_m`` [m], ``branch`` (str), ``valid`` (bool)."""
    def run(self, errors: "np.ndarray") -> Dict[str, "np.ndarray"]:
        """Every sample of a 1-D array of errors [m]: arrays keyed like ``update``; equal to
        calling ``update`` per sample."""
    def reset(self) -> None:
        """Back to the state before the first sample."""

_Params = Union[Mapping[str, Any], Iterable[str]]
_Path = Union[str, bytes, "os.PathLike[str]", "os.PathLike[bytes]"]

def run(
    scenario: Scenario,
    controller: Optional[_ControllerSpec] = None,
    seed: Optional[int] = None,
    trace: bool = True,
    plant: Optional[Any] = None,
) -> Tuple[Dict[str, Any], Optional[Dict[str, "np.ndarray"]], float]: ...
def compare(
    scenario: Scenario,
    controllers: Sequence[_ControllerSpec],
    seeds: Optional[int] = None,
    robustness: bool = True,
    threads: Optional[int] = None,
    plant: Optional[Any] = None,
) -> Dict[str, Any]: ...
def sweep(
    scenario: Scenario,
    params: _Params,
    seeds: Optional[int] = None,
    out: Optional[_Path] = None,
    shard: Optional[Union[Tuple[int, int], str]] = None,
    threads: Optional[int] = None,
    plant: Optional[Any] = None,
) -> Tuple[Dict[str, "np.ndarray"], Dict[str, Any]]: ...
def check_plant(plant: Any) -> None:
    """Checks a ``smcbench.Plant`` (ValueError naming the field)."""
def sweep_runs(scenario: Scenario, params: _Params, seeds: Optional[int] = None) -> int:
    """The number of runs (cells × seeds) of the sweep, its grid checked as ``sweep`` does."""
def param_specs(params: _Params) -> List[str]:
    """The ``--param`` specs of ``params`` as the sweep's manifest records them."""
def design(
    d_over_u: Optional[float] = None,
    beta1: Optional[float] = None,
    beta2: Optional[float] = None,
    jhat_max: Optional[float] = None,
    scenario: Optional[Scenario] = None,
) -> Dict[str, Any]:
    """The design numbers of ES-SOSMC (the object of ``design --json``): derived bounds.
    ``d_over_u``: R = D/U in (0, 1) (normalized U = 1); without it, the scenario's D/(K·U)."""
def chatter(
    beta1: float,
    beta2: float,
    lag: float,
    gain: Optional[float] = None,
    amplitude: float = 0.8,
    simulate: bool = False,
) -> Dict[str, Any]:
    """Harmonic balance of ES-SOSMC with actuator lag ``lag`` [s] (``chatter --json``):
    omega [rad/s], freq_hz [Hz], amplitude [m], on_fraction. ``gain`` g [(m/s²)/V] of
    σ̈ = g·v (default 3.28/0.538, the voice coil's K/m), ``amplitude`` U [V]."""
def controllers() -> List[str]:
    """The built-in controller names, in report order."""
def metric_info() -> List[Tuple[str, str, str]]:
    """The metric registry: (name, unit, meaning)."""



@final
class _Identification:
    """The result of ``identify`` (see ``smcbench.identify``)."""

    @property
    def summary(self) -> IdentifySummary:
        """The object of ``identify --json``."""
    @property
    def fits(self) -> List[Dict[str, Any]]:
        """Per log: ``log``, ``rate`` [Hz], arrays ``measured``, ``fitted``, ``residual`` [m]."""
    @property
    def scenario(self) -> Scenario:
        """The identified scenario by the CLI's rule (ValueError when refused)."""
    @property
    def comments(self) -> List[str]:
        """The comment lines identified.toml carries above the scenario."""

_RawLog = Union[str, bytes, "os.PathLike[str]", Tuple[str, Dict[str, Any]]]

def replay(
    logs: Sequence[_RawLog],
    scenario: Optional[Scenario] = None,
    controllers: Optional[Sequence[str]] = None,
    columns: Optional[List[Tuple[str, str]]] = None,
    scale: Optional[List[Tuple[str, float]]] = None,
    log_format: Union[None, str, "os.PathLike[str]"] = None,
) -> Dict[str, Any]: ...
def identify(
    logs: Sequence[_RawLog],
    mass: float,
    scenario: Optional[Scenario] = None,
    window: float = 0.1,
    fix: Optional[Sequence[str]] = None,
    columns: Optional[List[Tuple[str, str]]] = None,
    scale: Optional[List[Tuple[str, float]]] = None,
    log_format: Union[None, str, "os.PathLike[str]"] = None,
    allow_undetermined: bool = False,
    retune_feedforward: bool = False,
    delay_search: Optional[int] = None,
    refine_window: float = 1.0,
    cogging_period_search: Optional[Tuple[float, float, int]] = None,
) -> _Identification: ...
