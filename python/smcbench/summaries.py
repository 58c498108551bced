"""The shapes of the summaries smcbench returns, as ``TypedDict``s: what ``run`` (``Run.metrics``),
``compare``, ``identify`` (``.summary``) give back, key by key, for type checkers and editors.

They are the objects of the CLI's ``--json`` (``smcbench run --json``, ``compare --json``,
``identify --json``); the test suite checks every key and every value's type against what the
functions return, so these stay what the library writes. A value that does not exist (a run
that never settled, an empty steady-state window, an undetermined standard error) is ``None``,
never a plausible number. Units are SI (m, s, V, N) unless the key says otherwise.
"""

from __future__ import annotations

from typing import Any, Dict, List, Optional, TypedDict, Union

__all__ = [
    "DisturbanceComponents",
    "RunSummary",
    "Finding",
    "Prediction",
    "CompareSummary",
    "Estimate",
    "Feedforward",
    "FitSummary",
    "IdentifySummary",
]


class DisturbanceComponents(TypedDict):
    """Each disturbance component's bound over the run [N] and their sum (``total``)."""

    coulomb: float
    viscous: float
    cogging: float
    constant: float
    random: float
    gain_ripple: float
    gravity_residual: float
    total: float


class _RunSummaryKeys(TypedDict):
    controller: str
    seed: int
    duration: float
    samples: int
    energy: float
    energy_total: float
    on_fraction: float
    commutations: int
    settling_time: Optional[float]
    ss_rms: Optional[float]
    ss_max: Optional[float]
    ss_rms_measured: Optional[float]
    ss_max_measured: Optional[float]
    final_error: Optional[float]
    chatter_freq: Optional[float]
    chatter_freq_hz: Optional[float]
    chatter_amp: Optional[float]
    chatter_at_edge: bool
    disturbance_bound: Optional[float]
    disturbance_design_bound: float
    authority: float
    disturbance_exceeds_authority: Optional[bool]
    disturbance_exceeds_design_bound: Optional[bool]
    disturbance_components: Optional[DisturbanceComponents]
    sigma_m_updates: int
    invalid_samples: int
    speed_max: float
    version: str
    scenario: Dict[str, Any]


class RunSummary(_RunSummaryKeys, total=False):
    """One run's metrics (``smcbench run --json``): energy [V·s], settling time [s], steady-state
    errors [m], chattering frequency [rad/s] (``chatter_freq_hz`` in Hz) and amplitude [m], …;
    ``diverged_at`` [s] and ``samples_simulated`` only on a run that diverged."""

    diverged_at: float
    samples_simulated: int


class Finding(TypedDict):
    """One of the paper's five findings as ``compare`` checks it: ``status`` is ``"holds"``,
    ``"fails"`` or ``"not_evaluated"`` (then ``reason`` says why, and ``undefined`` names the
    values that do not exist); ``share`` the fraction of seeds on which it holds."""

    id: int
    title: str
    holds: bool
    status: str
    reason: Optional[str]
    share: float
    not_evaluated_share: float
    values: Dict[str, Optional[float]]
    undefined: Dict[str, str]


class Prediction(TypedDict):
    """The harmonic-balance prediction of ES-SOSMC's chattering: ``omega`` [rad/s], ``freq_hz``,
    ``amplitude_paper`` (eq. 27) and ``amplitude`` [m], ``on_fraction``."""

    omega: float
    freq_hz: float
    amplitude_paper: float
    amplitude: float
    on_fraction: float


class CompareSummary(TypedDict):
    """The benchmark (``smcbench compare --json``): per controller the run of the first seed
    (``runs``), the statistics over the seeds and how many settled, the five findings, the chattering
    prediction (None without a coil lag) and the robustness variants."""

    version: str
    seed: int
    seeds: List[int]
    controllers: List[str]
    runs: Dict[str, RunSummary]
    statistics: Dict[str, Any]
    settled: Dict[str, int]
    findings: List[Finding]
    prediction: Optional[Prediction]
    robustness: List[Dict[str, Any]]
    scenario: Dict[str, Any]


class Estimate(TypedDict):
    """One identified parameter: its ``value`` and, when fitted, ``std_error`` and ``ci99`` (the
    99 % interval, ``[low, high]``); ``determined`` False with the reason in ``note``."""

    name: str
    unit: str
    initial: float
    value: float
    fixed: bool
    std_error: Optional[float]
    ci99: Optional[List[float]]
    determined: bool
    note: Optional[str]


class Feedforward(TypedDict):
    """The gravity feed-forward: the scenario's ``current`` u_gr [V], the gravity ``residual`` it
    leaves on the identified plant [N], and the ``cancelling`` u_gr = G/K [V]."""

    current: float
    residual: float
    cancelling: float


class FitSummary(TypedDict):
    """One log's fit in the summary (the arrays are ``fits`` of the identification)."""

    log: str
    rate: float
    residual_rms: float


class IdentifySummary(TypedDict):
    """The identification (``smcbench identify --json``): the six parameters, the residual
    against the logs' noise floor, the windows of the final fit (``window`` [s] each), the
    feed-forward (None when the residual or the gain is not determined), warnings, and the
    cogging-period and delay searches as ``[candidate, residual RMS]`` pairs (a period [m] or a
    delay [samples, an int], then [m])."""

    mass: float
    parameters: List[Estimate]
    scenario: Dict[str, Any]
    residual_rms: float
    noise_floor: float
    samples: int
    windows: int
    window: float
    fitted_values: int
    evaluations: int
    termination: str
    feedforward: Optional[Feedforward]
    correlation: List[List[float]]
    correlation_names: List[str]
    warnings: List[str]
    undetermined: List[str]
    transient: bool
    excursion_to_noise: Optional[float]
    log_warnings: List[Dict[str, Any]]
    cogging_period: float
    cogging_period_search: List[List[float]]
    delay: int
    delay_search: List[List[Union[int, float]]]
    fits: List[FitSummary]
