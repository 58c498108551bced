"""smcbench: simulate and benchmark second-order sliding-mode controllers from Python.

The same library as the ``smcbench`` command line, so every number is bit-identical to the
CLI's (``run --json``, ``compare --json``, ``sweep``'s ``results.csv``). Units are SI: positions
in m, velocities in m/s, times in s, voltages in V, forces in N, frequencies in Hz (but
``chatter_freq``, an angular frequency, in rad/s; ``chatter_freq_hz`` in Hz) and the energy
E = T_s·Σ|u_sm| in V·s.

>>> import smcbench
>>> s = smcbench.Scenario.default().replace({"controller.beta1": 0.9})
>>> r = smcbench.run(s, controller="es-sosmc", seed=1)
>>> r.metrics["energy"]          # V·s, as `smcbench run --json --set controller.beta1=0.9`
>>> r.trace["x"]                 # m, one float64 per control sample

Long calls (``run``, ``compare``, ``sweep``) release the GIL, use every core (``compare`` and
``sweep``) and stop on Ctrl-C with KeyboardInterrupt. Bad input raises ValueError with the
message the CLI prints.
"""

from __future__ import annotations

import operator as _operator
import os as _os
from typing import Any, Callable, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple, Union, cast

import numpy as _np

from . import _smcbench
from .summaries import CompareSummary, IdentifySummary, RunSummary
from ._smcbench import (
    Controller,
    Scenario,
    ScenarioError,
    chatter,
    controllers,
    design,
    metric_info,
)

__version__ = _smcbench.__version__

#: The columns of ``trace.csv`` (and of ``Run.trace``) that are float64, in file order.
TRACE_COLUMNS = tuple(_smcbench.TRACE_COLUMNS)

__all__ = [
    "Scenario",
    "ScenarioError",
    "Run",
    "Rows",
    "Controller",
    "Plant",
    "run",
    "compare",
    "sweep",
    "design",
    "chatter",
    "replay",
    "identify",
    "Replay",
    "controllers",
    "metric_info",
    "TRACE_COLUMNS",
    "RunSummary",
    "CompareSummary",
    "IdentifySummary",
]

ControllerSpec = Union[str, Callable[[float, float], float], Tuple[str, Callable[[float, float], float]]]


def _takes_d(f: Callable[..., Any]) -> bool:
    """Whether ``f`` takes the disturbance as a fourth argument: ``f(t, y, u, d)`` (True)
    or ``f(t, y, u)`` (False); TypeError for any other signature."""
    import inspect

    try:
        sig = inspect.signature(f)
    except (TypeError, ValueError):  # a builtin or compiled callable: assume the full form
        return True
    for n, takes in ((4, True), (3, False)):
        try:
            sig.bind(*([0.0] * n))
            return takes
        except TypeError:
            pass
    raise TypeError(f"Plant f{sig}: allowed f(t, y, u, d) -> dy or f(t, y, u) -> dy")


class Plant:
    """Your own plant: the ODE ẏ = f(t, y, u, d) of any order (2 ..= 16 states), run by
    ``run``, ``compare``, ``sweep`` and ``smcbench.dask.sweep`` (``plant=``) with the
    scenario's sensor, noise, disturbance, estimator and controller, integrated by the
    library's fixed-step RK4 (``integrator.substeps`` steps per control period, the input
    held). The controller stays a built-in one (or a Python law).

    ``f(t, y, u, d) -> dy``: t [s], y the state (a float64 numpy array: write it with numpy
    expressions or index it), u [V] the held input (gain ripple applied), d the scenario's
    ``[disturbance]`` at this state as a force on the position coordinate; returns the
    derivative, any sequence of len(y0) floats. ``f(t, y, u)`` works too when the scenario's
    disturbance is off (else ValueError: nothing would apply it). A derivative that is not
    finite stops the run as diverged at that sample (``diverged_at``); an exception in ``f``
    stops the call and is raised.

    ``y0``: the initial state; ``y0[position]`` must equal the scenario's ``plant.x0``.
    ``position``, ``velocity``: the indices of x and ẋ in y (defaults 0 and 1).
    ``mass``, ``gain``, ``lag``, ``feedforward``: the nominal model m·ẍ = v, μ·v̇ = K·u − v
    and constant feedforward u_gr [V] that the surface, the gain rules, the findings and the
    design see (m > 0, K > 0, μ ≥ 0). ``force(y, u) -> float``: the actuator's output for the
    trace's ``force`` column (default K·u). ``name``: for reports (``custom_plant`` in the
    summary; such a summary cannot be reloaded as a scenario).

    What ``f`` adds to the nominal model is unknown to the library, so the summaries'
    ``disturbance_bound``, ``disturbance_components`` and ``disturbance_exceeds_*`` are None
    (a bound of the scenario's ``[disturbance]`` alone would understate |d|).

    Each call of ``f`` holds the GIL: expect about 4·substeps calls of a few µs per control
    sample (a 10 000-sample run takes a fraction of a second).
    """

    def __init__(
        self,
        f: Callable[..., Any],
        y0: Sequence[float],
        position: int = 0,
        velocity: int = 1,
        gain: float = 1.0,
        mass: float = 1.0,
        lag: float = 0.0,
        feedforward: float = 0.0,
        force: Optional[Callable[[Any, float], float]] = None,
        name: str = "python-plant",
    ):
        if not callable(f):
            raise TypeError(f"Plant f: {type(f).__name__} is not callable: allowed f(t, y, u, d) -> dy")
        y = _np.asarray(y0, dtype=float)
        if y.ndim != 1:
            raise ValueError(f"Plant y0: a {y.ndim}-D array: allowed a 1-D sequence of floats")
        self.f = f
        self.takes_d = _takes_d(f)
        self.y0 = tuple(float(v) for v in y)
        self.position = _operator_index(position, "Plant position")
        self.velocity = _operator_index(velocity, "Plant velocity")
        self.mass = float(mass)
        self.gain = float(gain)
        self.lag = float(lag)
        self.feedforward = float(feedforward)
        self.force = force
        self.name = str(name)
        _smcbench.check_plant(self)

    def __repr__(self) -> str:
        return (
            f"Plant({self.name!r}, {len(self.y0)} states, mass={self.mass}, gain={self.gain}, "
            f"lag={self.lag})"
        )


class Run:
    """One closed-loop run.

    ``metrics``: the summary, exactly the object of ``smcbench run --json`` (same keys, same
    values bit for bit): ``energy`` [V·s], ``settling_time`` [s] (None when the run never
    settled), ``ss_max``/``ss_rms`` [m], ``chatter_freq`` [rad/s] (``chatter_freq_hz`` the
    same in Hz), …, the scenario and the seed.

    ``trace``: the columns of ``trace.csv`` as 1-D numpy arrays, one entry per control sample:
    t [s], x [m], xdot [m/s], force [N], x_meas [m], w [m/s], sigma [m], sigma_m [m], u_sm [V],
    u [V], energy [V·s] (float64), branch (str), sigma_m_updated (bool), seed (uint64).
    Empty dict when run with ``trace=False``.

    ``seconds``: the time [s] the Rust engine took for the run (without the call's overhead:
    converting arguments and results).
    """

    __slots__ = ("metrics", "trace", "seconds")

    def __init__(self, metrics: RunSummary, trace: Dict[str, _np.ndarray], seconds: float = 0.0):
        self.metrics = metrics
        self.trace = trace
        self.seconds = seconds

    def to_pandas(self):
        """The trace as a pandas DataFrame (requires pandas)."""
        import pandas as pd

        return pd.DataFrame(self.trace)

    def to_polars(self):
        """The trace as a polars DataFrame (requires polars)."""
        import polars as pl

        return pl.DataFrame(self.trace)

    def __repr__(self) -> str:
        m = self.metrics
        return (
            f"Run(controller={m.get('controller')!r}, seed={m.get('seed')}, "
            f"energy={m.get('energy')} V·s, samples={m.get('samples')})"
        )


def run(
    scenario: Scenario,
    controller: Optional[ControllerSpec] = None,
    seed: Optional[int] = None,
    trace: bool = True,
    plant: Optional[Plant] = None,
) -> Run:
    """One closed-loop run of ``controller`` on ``scenario`` with ``seed``, as
    ``smcbench run --json --scenario FILE`` runs the scenario's file: by default the
    scenario's own ``controller.kind`` and ``seed``; arguments given here take precedence.

    ``controller``: a built-in name (``smcbench.controllers()``), None (default) for the
    scenario's ``controller.kind``, or your own law as a Python callable ``f(e, w) -> u``
    (e [m], w [m/s], u [V], clipped to ±U; a ``reset()`` method, if any, is called before the
    run), also as ``(name, f)``; its name must be non-empty and none of the built-in names
    (ValueError, as in ``compare``). A Python law is called with the GIL held at every
    sample: expect about 1 µs per sample instead of about 0.1 µs. Its summary cannot be
    reloaded as a scenario (``Scenario.from_toml``/``from_dict`` refuse it: the law is not in
    the file).

    ``seed``: the seed of every random stream, an integer in 0 ..= 2⁶⁴−1 (numpy integers
    too; out of range a ValueError); None (default): the scenario's ``seed``.
    ``trace``: keep every sample (``Run.trace``); False is faster and needs no memory.
    ``plant``: your own plant (``smcbench.Plant``) instead of the scenario's ``plant.kind``.
    """
    metrics, columns, seconds = _smcbench.run(scenario, controller, seed, trace, plant)
    return Run(cast(RunSummary, metrics), dict(columns) if columns is not None else {}, seconds)


def compare(
    scenario: Scenario,
    controllers: Sequence[ControllerSpec] = ("tsm", "es-sosmc"),
    seeds: int = 1,
    robustness: bool = True,
    threads: Optional[int] = None,
    plant: Optional[Plant] = None,
) -> CompareSummary:
    """The paper's benchmark: every controller on seeds s, s+1, …, s+seeds−1 from the
    scenario's seed, statistics over the seeds, the five findings and (``robustness``) the
    findings under the scenario variants. Returns the object of ``smcbench compare --json``.

    ``controllers``: a sequence (list or tuple; a lone string is refused with TypeError) that
    may mix built-in names and Python callables ``f(e, w) -> u`` (see ``run``).
    ``seeds``, ``threads``: integers (numpy integers too). ``threads``: worker threads
    (None: all cores). Ctrl-C stops the call within a moment (KeyboardInterrupt), Python
    controllers too. ``plant``: your own plant (``smcbench.Plant``) for every run; the
    findings use its nominal model, and the summary names it (``custom_plant``).
    """
    return cast(CompareSummary, _smcbench.compare(scenario, controllers, seeds, robustness, threads, plant))


def param_specs(params: Union[Mapping[str, Any], Iterable[str]]) -> list:
    """The CLI's ``--param`` specs of a ``params`` mapping, as the sweep's manifest records
    them: a tuple ``(start, stop, n)`` is the range ``key=start:stop:n`` (n evenly spaced
    values, both ends included), a list (or numpy array, range) is ``key=v1,v2,…`` with each
    value kept with its type (strings quoted when they are not bare words, e.g. ``"1"``);
    a string is taken as the spec's right-hand side. A list of specs is checked and given
    back."""
    return _smcbench.param_specs(params)


class Rows(dict):
    """A sweep's rows: a dict of 1-D numpy arrays, one entry per run, sorted by (cell, seed).

    Columns as in ``results.csv``: cell, seed (uint64), one per swept key (float64, or str for
    text values), controller (str), admissible (bool), error (str, empty when the cell ran),
    then every metric (float64 in its unit, NaN where undefined, e.g. a run that never
    settled). ``report``: what the call did (runs made, already done, seconds, threads).
    """

    report: Dict[str, Any]

    def __init__(self, columns: Mapping[str, _np.ndarray], report: Optional[Dict[str, Any]] = None):
        super().__init__(columns)
        self.report = dict(report or {})

    @property
    def nrows(self) -> int:
        """Number of rows (runs)."""
        return len(self["cell"]) if "cell" in self else 0

    @property
    def arrow(self):
        """The rows as a pyarrow Table (requires pyarrow)."""
        return self.to_arrow()

    def to_arrow(self):
        """The rows as a pyarrow Table (requires pyarrow)."""
        import pyarrow as pa

        return pa.table({k: v for k, v in self.items()})

    def to_pandas(self):
        """The rows as a pandas DataFrame (requires pandas)."""
        import pandas as pd

        return pd.DataFrame(dict(self))

    def to_polars(self):
        """The rows as a polars DataFrame (requires polars)."""
        import polars as pl

        return pl.DataFrame(dict(self))


def sweep(
    scenario: Scenario,
    params: Union[Mapping[str, Any], Iterable[str]],
    seeds: int = 1,
    out: Optional[Union[str, bytes, "_os.PathLike"]] = None,
    shard: Optional[Union[Tuple[int, int], str]] = None,
    threads: Optional[int] = None,
    plant: Optional[Plant] = None,
) -> Rows:
    """A grid over scenario keys × seeds, on every core (``smcbench sweep``).

    ``params``: ``{"controller.beta1": (0.5, 0.95, 10), "controller.beta2": [0.0, 0.1]}`` —
    a tuple ``(start, stop, n)`` is ``key=start:stop:n``, a list is the values as they are
    (the first key varies slowest): each value keeps its Python type, so a string is one
    value (commas and all), ``"1"`` is a string, ``True`` a bool (and a swept bool key comes
    back as a bool column). A string instead of a list is the ``--param`` right-hand side;
    a list of ``--param`` specs works too. ``seeds``: seeds s … s+seeds−1 from the
    scenario's seed per cell.

    ``out``: a directory (str, bytes or os.PathLike) that gets the CLI's files
    (manifest.json, results.csv, cells.csv and, for two range keys, the heat maps); a sweep
    already there is resumed (an interrupted call, e.g. by Ctrl-C, leaves only complete
    rows). Without ``out`` a temporary directory is used.
    ``shard=(i, n)`` or ``"i/n"``: only the runs with id mod n = i−1 (as ``--shard i/n``).

    ``plant``: your own plant (``smcbench.Plant``) for every cell (the manifest records its
    name and nominal model; a resume must give the same).

    Returns the rows (``Rows``, a dict of numpy arrays) sorted by (cell, seed): the same rows
    whatever the thread count, shard or order.
    """
    cols, report = _smcbench.sweep(scenario, params, seeds, out, shard, threads, plant)
    return Rows(cols, report)


# --- the rig: replay and identify ---------------------------------------------------------

#: A log: a CSV file (path), a pandas or polars DataFrame, or a mapping of column names to
#: 1-D arrays, with one row per control sample.
LogLike = Union[str, bytes, "_os.PathLike[str]", Mapping[str, Any], Any]


def _pairs(what: str, mapping: Optional[Mapping[str, Any]], value: Callable[[Any], Any]) -> Optional[List[Tuple[str, Any]]]:
    """A ``columns=``/``scale=`` mapping as (signal, value) pairs, in its order."""
    if mapping is None:
        return None
    if isinstance(mapping, (str, bytes)) or not isinstance(mapping, Mapping):
        raise TypeError(f"{what}: a mapping like {{'t': …, 'x': …}}, not {type(mapping).__name__}")
    pairs = []
    for k, v in mapping.items():
        if not isinstance(k, str):
            raise TypeError(f"{what}: a key is a signal name (t, x, u, u_sm) as a str, not {type(k).__name__}")
        pairs.append((k, value(v)))
    return pairs


def _operator_index(v: Any, what: str) -> int:
    if isinstance(v, bool):
        raise TypeError(f"{what}: an integer, not a bool")
    try:
        return int(_operator.index(v))
    except TypeError:
        raise TypeError(f"{what}: an integer, not {type(v).__name__}") from None


def _period_search(v: Any) -> Tuple[float, float, int]:
    """``cogging_period_search`` as the extension takes it: (MIN, MAX, N)."""
    if isinstance(v, (str, bytes)) or not isinstance(v, Sequence) or len(v) != 3:
        raise TypeError("cogging_period_search: a (MIN, MAX, N) tuple, periods in m")
    return (float(v[0]), float(v[1]), _operator_index(v[2], "cogging_period_search's N"))


def _column_name(v: Any) -> str:
    if not isinstance(v, str):
        raise TypeError(f"columns: a column name is a str, not {type(v).__name__}")
    return v


def _factor(v: Any) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float, _np.integer, _np.floating)):
        raise TypeError(f"scale: a factor is a number, not {type(v).__name__}")
    return float(v)


def _logs(logs: Union[LogLike, Sequence[LogLike]]) -> list:
    """Each log as the extension takes it: a path, or (origin, {column: array})."""
    one = isinstance(logs, (str, bytes, _os.PathLike, Mapping)) or hasattr(logs, "columns")
    items: List[Any] = [logs] if one else list(logs)  # type: ignore[arg-type]
    out: List[Any] = []
    for i, log in enumerate(items, 1):
        if isinstance(log, (str, bytes, _os.PathLike)):
            out.append(log)
        elif hasattr(log, "columns") and hasattr(log, "__getitem__"):  # pandas, polars
            data = {str(c): _np.asarray(log[c].to_numpy()) for c in log.columns}
            out.append((f"log {i} ({type(log).__module__.split('.')[0]} DataFrame)", data))
        elif isinstance(log, Mapping):
            out.append((f"log {i}", {str(k): v for k, v in log.items()}))
        else:
            raise TypeError(
                f"logs: log {i} is a {type(log).__name__}: allowed a path, a DataFrame or a "
                "mapping of column names to arrays"
            )
    return out


class Replay:
    """A replay: ``summary`` (the object of ``smcbench replay --json``: per log the metrics
    a measurement allows, and the five findings when one log is TSM and one ES-SOSMC),
    ``findings`` (that list, or None) and ``logs``, per log the arrays ``t`` [s], ``x`` (the
    logged position [m]), ``u_sm`` [V] and ``simulation_x`` (the simulated run's measured
    position [m])."""

    def __init__(self, summary: Dict[str, Any], logs: List[Dict[str, Any]]) -> None:
        self.summary = summary
        self.logs = logs

    @property
    def findings(self) -> Optional[List[Dict[str, Any]]]:
        return self.summary.get("findings")

    def __repr__(self) -> str:
        kinds = ", ".join(log["controller"] for log in self.summary["logs"])
        return f"Replay({len(self.logs)} logs: {kinds})"


def replay(
    logs: Union[LogLike, Sequence[LogLike]],
    scenario: Optional[Scenario] = None,
    controllers: Optional[Sequence[str]] = None,
    columns: Optional[Mapping[str, str]] = None,
    scale: Optional[Mapping[str, float]] = None,
    log_format: Union[None, str, "_os.PathLike[str]"] = None,
) -> Replay:
    """``smcbench replay`` on logs in memory or on disk: the same metrics, findings and
    warnings as the CLI on the same numbers. ``columns`` maps ``t``, ``x`` and ``u`` (the
    total input) or ``u_sm`` to column names, ``scale`` gives factors to SI (``{"t": 1e-3,
    "x": 1e-3}`` for ms and mm), as ``--columns``/``--scale``; or ``log_format``, a ``[log]``
    TOML file. Without them the columns of trace.csv are read (t, x_meas, u_sm).
    ``controllers``: one name per log, in order (default: inferred from the control
    levels). Bad logs raise ValueError naming the log, the row (counted from 0; the line for
    a file) and the column."""
    out = _smcbench.replay(
        _logs(logs),
        scenario,
        list(controllers) if controllers is not None else None,
        _pairs("columns", columns, _column_name),
        _pairs("scale", scale, _factor),
        log_format,
    )
    return Replay(out["summary"], out["logs"])


def identify(
    logs: Union[LogLike, Sequence[LogLike]],
    mass: float,
    scenario: Optional[Scenario] = None,
    window: float = 0.1,
    fix: Sequence[str] = (),
    columns: Optional[Mapping[str, str]] = None,
    scale: Optional[Mapping[str, float]] = None,
    log_format: Union[None, str, "_os.PathLike[str]"] = None,
    allow_undetermined: bool = False,
    retune_feedforward: bool = False,
    delay_search: Optional[int] = None,
    refine_window: float = 1.0,
    cogging_period_search: Optional[Tuple[float, float, int]] = None,
) -> Any:
    """``smcbench identify``: the voice-coil parameters the logs determine, with the mass
    ``mass`` [kg] given, the fit starting from ``scenario`` (default: the paper's).
    ``window`` [s] the multiple-shooting windows of the first pass, ``refine_window`` [s]
    those of the second (``--refine-window``; 0: none), ``fix`` parameters held (gain, lag,
    gravity_residual, coulomb, viscous, cogging); ``delay_search``: search the measurement
    delay over 0 ..= that many samples (``--delay-search``; else the scenario's
    ``sensor.delay`` is held); ``cogging_period_search=(MIN, MAX, N)``: fit at N periods
    [m] from MIN to MAX and keep the smallest residual (``--cogging-period-search``); the
    logs as for ``replay``.

    Returns an object with ``summary`` (the object of ``identify --json``: estimates,
    standard errors, 99 % intervals, determined or not and why, ``feedforward``), ``fits``
    (per log the arrays ``measured``, ``fitted``, ``residual`` [m]), ``scenario`` (the
    identified scenario as identify writes identified.toml: ValueError while a fitted
    parameter is undetermined unless ``allow_undetermined``; with ``retune_feedforward`` its
    gravity feed-forward cancels the identified residual) and ``comments`` (the lines
    identified.toml carries above it)."""
    if isinstance(fix, str):
        raise TypeError("fix: a sequence of parameter names, not a str")
    return _smcbench.identify(
        _logs(logs),
        float(mass),
        scenario,
        float(window),
        list(fix),
        _pairs("columns", columns, _column_name),
        _pairs("scale", scale, _factor),
        log_format,
        bool(allow_undetermined),
        bool(retune_feedforward),
        None if delay_search is None else _operator_index(delay_search, "delay_search"),
        float(refine_window),
        None if cogging_period_search is None else _period_search(cogging_period_search),
    )


def __getattr__(name: str):
    # `smcbench.dask` without importing dask at `import smcbench`
    if name == "dask":
        import importlib

        return importlib.import_module(".dask", __name__)
    raise AttributeError(f"module 'smcbench' has no attribute {name!r}")
