"""Python types behave as Python users expect (issue 22, class 9), and Python artifacts rerun
what they record or refuse (class 2): one conversion layer in the extension, tested per kind
of value across every function that takes one."""

import json
import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

import smcbench

U64_MAX = 2**64 - 1


def short():
    return smcbench.Scenario.default().replace({"duration": 0.3, "metrics.steady_from": 0.2})


# --- integers: numpy integers are integers, seeds are u64 with a ValueError out of range ---


@pytest.mark.parametrize("value", [np.int64(3), np.uint64(3), np.int32(3), np.int8(3), 3])
def test_numpy_integer_sets_the_seed_as_an_integer(value):
    s = smcbench.Scenario.default().replace({"seed": value})
    assert s.get("seed") == 3 and type(s.get("seed")) is int


def test_numpy_integer_sets_an_integer_key_and_a_float_key():
    s = smcbench.Scenario.default()
    s.set("controller.beta1", np.float32(0.875))
    s.set("duration", np.int64(2))
    assert s.get("controller.beta1") == 0.875 and s.get("duration") == 2.0
    s.set("controller.detector", np.str_("hysteresis"))
    assert s.get("controller.detector") == "hysteresis"


@pytest.mark.parametrize("seed", [0, 1, 2**63 - 1, 2**63, U64_MAX])
def test_seed_is_an_int_at_every_size_and_round_trips(seed):
    s = smcbench.Scenario.default().replace({"seed": seed})
    assert s.get("seed") == seed and type(s.get("seed")) is int
    d = s.to_dict()
    assert d["seed"] == seed and type(d["seed"]) is int
    assert smcbench.Scenario.from_dict(d) == s
    assert smcbench.Scenario.from_dict(json.loads(json.dumps(d))) == s


@pytest.mark.parametrize("bad", [-1, 2**64, -(2**70)])
def test_seed_out_of_range_is_a_value_error_naming_the_seed_and_range(bad):
    with pytest.raises(ValueError, match=r"seed = -?\d+ is out of range: allowed an integer in 0 \.\.= 18446744073709551615"):
        smcbench.run(short(), seed=bad, trace=False)
    with pytest.raises(ValueError, match=r"seed = -?\d+ is out of range"):
        smcbench.Scenario.default().replace({"seed": bad})


def test_run_takes_a_numpy_seed_and_a_seed_above_2_63():
    a = smcbench.run(short(), seed=np.uint64(7), trace=False).metrics
    b = smcbench.run(short(), seed=7, trace=False).metrics
    assert a == b and a["seed"] == 7
    big = smcbench.run(short(), seed=U64_MAX, trace=False).metrics
    assert big["seed"] == U64_MAX


def test_counts_refuse_negative_with_a_value_error_and_take_numpy():
    with pytest.raises(ValueError, match=r"seeds = -2 is out of range"):
        smcbench.compare(short(), seeds=-2)
    with pytest.raises(ValueError, match=r"threads = 0 is out of range"):
        smcbench.sweep(short(), {"controller.beta2": [0.0]}, threads=0)
    with pytest.raises(TypeError, match=r"seeds = 1.5"):
        smcbench.sweep(short(), {"controller.beta2": [0.0]}, seeds=1.5)
    rows = smcbench.sweep(short(), {"controller.beta2": [0.0]}, seeds=np.int64(2), threads=np.int32(1))
    assert rows.nrows == 2


# --- a str where a sequence is expected is refused, never iterated ---


def test_compare_with_a_str_for_controllers_is_a_type_error_not_its_letters():
    with pytest.raises(TypeError, match=r"controllers = 'tsm': a string, allowed a sequence"):
        smcbench.compare(short(), controllers="tsm", robustness=False)


def test_sweep_with_a_str_for_params_is_a_type_error():
    with pytest.raises(TypeError, match=r"params = 'controller.beta2=0.0,0.1': a string"):
        smcbench.sweep(short(), "controller.beta2=0.0,0.1")


# --- shard: "K/N" or (K, N) ---


@pytest.mark.parametrize("shard", ["1/2", (1, 2), [1, 2], (np.int64(1), np.int64(2)), " 1 / 2 "])
def test_shard_as_text_or_pair(shard):
    params = {"controller.beta2": [0.0, 0.1, 0.2]}
    rows = smcbench.sweep(short(), params, seeds=1, shard=shard)
    assert list(rows["cell"]) == [0, 2]


@pytest.mark.parametrize("shard", ["3/2", "0/2", "1-2", "a/b", (1, 2, 3), (0, 1)])
def test_bad_shard_is_a_value_error(shard):
    with pytest.raises(ValueError, match="shard"):
        smcbench.sweep(short(), {"controller.beta2": [0.0]}, shard=shard)


# --- sweep values keep their Python types ---


def test_sweep_string_with_a_comma_is_one_cell():
    rows = smcbench.sweep(short(), {"name": ["x,y"]}, seeds=1)
    assert rows.nrows == 1 and list(rows["name"]) == ["x,y"]


def test_sweep_numeric_looking_string_for_a_string_key_is_accepted():
    rows = smcbench.sweep(short(), {"name": ["1", "two"]}, seeds=1)
    assert list(rows["name"]) == ["1", "two"]
    assert rows["name"].dtype.kind == "U"


def test_sweep_bool_values_come_back_as_bools():
    rows = smcbench.sweep(short(), {"controller.init_phase": [True, False]}, seeds=1)
    assert rows["controller.init_phase"].dtype == bool
    assert list(rows["controller.init_phase"]) == [True, False]
    # numpy bools are bools too
    again = smcbench.sweep(short(), {"controller.init_phase": np.array([True, False])}, seeds=1)
    assert list(again["controller.init_phase"]) == [True, False]


def test_sweep_wrong_type_value_is_refused_naming_the_key():
    with pytest.raises(ValueError, match=r"params = name=1: name = 1 is refused"):
        smcbench.sweep(short(), {"name": [1]}, seeds=1)


def test_sweep_numpy_values_equal_python_values():
    a = smcbench.sweep(short(), {"controller.beta2": np.array([0.0, 0.1])}, seeds=1)
    b = smcbench.sweep(short(), {"controller.beta2": [0.0, 0.1]}, seeds=1)
    for k in a:
        assert np.array_equal(a[k], b[k], equal_nan=a[k].dtype.kind == "f"), k


def test_param_specs_of_typed_values():
    assert smcbench.param_specs({"name": ["1", "two"]}) == ['name="1",two']
    assert smcbench.param_specs({"controller.init_phase": [True]}) == ["controller.init_phase=true"]
    assert smcbench.param_specs({"controller.beta1": (np.float64(0.5), 0.9, np.int64(3))}) == [
        "controller.beta1=0.5:0.9:3"
    ]


# --- paths: str, bytes, os.PathLike ---


@pytest.mark.parametrize("kind", ["str", "bytes", "path"])
def test_sweep_out_takes_bytes_and_pathlike(tmp_path, kind, monkeypatch):
    monkeypatch.chdir(tmp_path)
    target = tmp_path / "out"
    out = {"str": str(target), "bytes": os.fsencode(str(target)), "path": target}[kind]
    smcbench.sweep(short(), {"controller.beta2": [0.0]}, seeds=1, out=out)
    assert (target / "results.csv").exists()
    # nothing written under a directory literally named after the bytes' repr
    assert sorted(os.listdir(tmp_path)) == ["out"]


def test_from_toml_takes_bytes_and_pathlike(tmp_path):
    p = tmp_path / "s.toml"
    s = smcbench.Scenario.default().replace({"controller.beta1": 0.9})
    p.write_text(s.to_toml())
    assert smcbench.Scenario.from_toml(os.fsencode(str(p))) == s
    assert smcbench.Scenario.from_toml(p) == s
    with pytest.raises(TypeError, match="allowed a path"):
        smcbench.Scenario.from_toml(3.5)


# --- from_dict: a non-finite float names its key ---


@pytest.mark.parametrize("value,text", [(float("nan"), "NaN"), (float("inf"), "inf"), (float("-inf"), "-inf")])
def test_from_dict_non_finite_is_a_value_error_naming_the_key(value, text):
    with pytest.raises(ValueError) as e:
        smcbench.Scenario.from_dict({"controller": {"beta1": value}})
    msg = str(e.value)
    assert "controller.beta1" in msg and "finite" in msg, msg
    assert "JSON" not in msg and "json" not in msg
    assert "\n" not in msg


def test_from_dict_takes_numpy_scalars():
    s = smcbench.Scenario.from_dict({"seed": np.int64(9), "controller": {"beta1": np.float64(0.9)}})
    assert s.get("seed") == 9 and s.get("controller.beta1") == 0.9


# --- run() honours the scenario's controller.kind and seed; custom names checked as in compare ---


def test_run_honours_the_scenarios_controller_kind_and_seed(cli_json, tmp_path):
    s = short().replace({"controller.kind": "tsm"}, seed=5)
    r = smcbench.run(s, trace=False).metrics
    assert r["controller"] == "tsm" and r["seed"] == 5
    p = tmp_path / "s.toml"
    p.write_text(s.to_toml())
    assert r == cli_json("run", "--json", "--scenario", p)
    # explicit arguments take precedence
    r2 = smcbench.run(s, controller="es-sosmc", seed=2, trace=False).metrics
    assert r2["controller"] == "es-sosmc" and r2["seed"] == 2


@pytest.mark.parametrize("name", ["tsm", "es-sosmc", "", "  "])
def test_run_refuses_a_custom_law_named_like_a_builtin_or_empty(name):
    law = (name, lambda e, w: 0.0)
    with pytest.raises(ValueError) as run_err:
        smcbench.run(short(), controller=law, trace=False)
    with pytest.raises(ValueError) as compare_err:
        smcbench.compare(short(), controllers=[law], robustness=False)
    assert str(run_err.value) == str(compare_err.value)
    assert "custom controller name" in str(run_err.value)


# --- round trip: to_dict -> from_dict -> rerun is bit-identical; a custom summary refuses ---


def test_to_dict_from_dict_rerun_is_bit_identical():
    s = short().replace({"controller.kind": "sosmc", "controller.beta1": 0.9}, seed=2**63 + 5)
    t = smcbench.Scenario.from_dict(s.to_dict())
    assert t == s
    a = smcbench.run(s, trace=False).metrics
    b = smcbench.run(t, trace=False).metrics
    assert json.dumps(a) == json.dumps(b)
    assert a["controller"] == "sosmc" and a["seed"] == 2**63 + 5


def test_run_summary_reruns_bit_identically(tmp_path):
    s = short().replace({"controller.kind": "tsm"}, seed=11)
    a = smcbench.run(s, trace=False).metrics
    p = tmp_path / "summary.json"
    p.write_text(json.dumps(a))
    for t in (smcbench.Scenario.from_toml(p), smcbench.Scenario.from_dict(a)):
        assert json.dumps(smcbench.run(t, trace=False).metrics) == json.dumps(a)


def test_custom_controller_summary_refuses_to_load(tmp_path):
    r = smcbench.run(short(), controller=("mylaw", lambda e, w: -0.5 * e), trace=False).metrics
    assert r["controller"] == "mylaw"
    p = tmp_path / "summary.json"
    p.write_text(json.dumps(r))
    want = r"made by the custom controller 'mylaw'.*it cannot be rerun"
    with pytest.raises(ValueError, match=want) as e:
        smcbench.Scenario.from_toml(p)
    assert "\n" not in str(e.value)
    with pytest.raises(ValueError, match=want):
        smcbench.Scenario.from_dict(r)
    # the scenario inside is a scenario: it loads, to be run again with the law
    assert smcbench.Scenario.from_dict(r["scenario"]).get("seed") == 1


def test_compare_summary_with_a_custom_controller_refuses_to_load(tmp_path):
    c = smcbench.compare(short(), controllers=["tsm", ("mylaw", lambda e, w: -0.5 * e)], robustness=False)
    with pytest.raises(ValueError, match=r"made by the custom controller 'mylaw'"):
        smcbench.Scenario.from_dict(c)
    builtin = smcbench.compare(short(), controllers=["tsm", "es-sosmc"], robustness=False)
    assert smcbench.Scenario.from_dict(builtin) == short()


# --- the docstring's units ---


def test_chatter_freq_is_documented_in_rad_per_s():
    doc = smcbench.Run.__doc__
    assert "``chatter_freq`` [rad/s]" in doc and "``chatter_freq`` [Hz]" not in doc


# --- Ctrl-C in compare with a slow Python controller ---

SLOW_COMPARE = textwrap.dedent(
    """
    import sys, time, smcbench
    def slow(e, w):
        time.sleep(0.0002)
        return -e
    s = smcbench.Scenario.default().replace({"duration": 2.0})
    print("start", flush=True)
    try:
        smcbench.compare(s, controllers=[("slow", slow)], seeds=8, robustness=False, threads=1)
    except KeyboardInterrupt:
        print("interrupted", flush=True)
        sys.exit(3)
    print("finished", flush=True)
    """
)


def test_ctrl_c_stops_compare_with_a_slow_python_controller_promptly():
    p = subprocess.Popen([sys.executable, "-c", SLOW_COMPARE], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline().strip() == "start"
        time.sleep(1.5)
        p.send_signal(signal.SIGINT)
        t0 = time.monotonic()
        out, err = p.communicate(timeout=15)
        dt = time.monotonic() - t0
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    assert p.returncode == 3 and "interrupted" in out, (p.returncode, out, err)
    assert dt < 5.0, dt


# --- dask: shards checked and capped at the number of runs ---


@pytest.mark.parametrize("shards", [-3, 0])
def test_dask_sweep_refuses_non_positive_shards(shards):
    pytest.importorskip("distributed")
    import smcbench.dask

    class NoClient:
        def submit(self, *a, **k):  # pragma: no cover - must not be reached
            raise AssertionError("a task was submitted")

    with pytest.raises(ValueError, match=rf"shards = {shards} is out of range"):
        smcbench.dask.sweep(NoClient(), short(), {"controller.beta2": [0.0, 0.1]}, seeds=2, shards=shards)


def test_dask_shard_count_is_capped_at_the_runs():
    import smcbench.dask

    assert smcbench.dask.shard_count(2000, 4, 1) == 4
    assert smcbench.dask.shard_count(np.int64(3), 4, 1) == 3
    assert smcbench.dask.shard_count(None, 100, 3) == 6
    assert smcbench.dask.shard_count(None, 2, 3) == 2
    with pytest.raises(TypeError):
        smcbench.dask.shard_count(2.5, 4, 1)


def test_dask_sweep_with_more_shards_than_runs_uses_one_task_per_run():
    distributed = pytest.importorskip("distributed")
    import smcbench.dask

    params = {"controller.beta2": [0.0, 0.1], "name": ["a,b", "1"]}
    local = smcbench.sweep(short(), params, seeds=1)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        t0 = time.monotonic()
        remote = smcbench.dask.sweep(client, short(), params, seeds=1, shards=2000)
        dt = time.monotonic() - t0
    assert remote.report["shards"] == 4
    assert dt < 10.0, dt
    for k in local:
        assert np.array_equal(local[k], remote[k], equal_nan=local[k].dtype.kind == "f"), k


def _conforms(value, hint, path):
    """Whether ``value`` has the shape of the type ``hint`` (TypedDicts key by key, exactly)."""
    import typing

    if hint is typing.Any:
        return
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin is typing.Union:
        if value is None:
            assert type(None) in args, f"{path}: None where {hint} is required"
            return
        errors = []
        for inner in [a for a in args if a is not type(None)]:
            try:
                return _conforms(value, inner, path)
            except AssertionError as e:
                errors.append(str(e))
        raise AssertionError(f"{path}: {value!r} is none of {hint}: {errors}")
    if hasattr(hint, "__required_keys__"):
        assert isinstance(value, dict), f"{path}: {type(value).__name__}, not a dict"
        hints = typing.get_type_hints(hint)
        missing = hint.__required_keys__ - value.keys()
        extra = value.keys() - hints.keys()
        assert not missing and not extra, f"{path}: missing {sorted(missing)}, not declared {sorted(extra)}"
        for k, v in value.items():
            _conforms(v, hints[k], f"{path}.{k}")
        return
    if origin in (list, dict):
        assert isinstance(value, origin), f"{path}: {type(value).__name__}, not {origin.__name__}"
        if origin is list:
            for i, v in enumerate(value):
                _conforms(v, args[0], f"{path}[{i}]")
        else:
            for k, v in value.items():
                _conforms(k, args[0], f"{path} key")
                _conforms(v, args[1], f"{path}[{k!r}]")
        return
    if hint is float:
        assert isinstance(value, float), f"{path}: {value!r} is not a float"
    elif hint is int:
        assert isinstance(value, int) and not isinstance(value, bool), f"{path}: {value!r} is not an int"
    else:
        assert isinstance(value, hint), f"{path}: {value!r} is not a {hint.__name__}"


def test_the_summary_typeddicts_are_what_the_functions_return():
    # every key declared and no other, every value of its declared type: on a settled run,
    # a diverged one (its optional keys), the benchmark, and an identification with searches
    from smcbench.summaries import CompareSummary, IdentifySummary, RunSummary
    import pandas as pd
    import pathlib

    s = smcbench.Scenario()
    _conforms(smcbench.run(s).metrics, RunSummary, "run")
    bad = s.replace({"disturbance.viscous": 1e308})
    diverged = smcbench.run(bad).metrics
    assert "diverged_at" in diverged, sorted(diverged)
    _conforms(diverged, RunSummary, "diverged run")
    _conforms(smcbench.compare(s, seeds=2, robustness=True), CompareSummary, "compare")
    rig = pathlib.Path(__file__).resolve().parents[2] / "testdata" / "rig"
    log = pd.read_csv(rig / "rig-tsm.csv").iloc[:3000]
    fmt = dict(columns={"t": "time_ms", "x": "pos_mm", "u": "u_V"}, scale={"t": 1e-3, "x": 1e-3})
    id = smcbench.identify(
        log, 0.538, fix=("lag", "coulomb", "viscous"), delay_search=1,
        cogging_period_search=(0.009, 0.011, 2), **fmt,
    )
    _conforms(id.summary, IdentifySummary, "identify")
    # and a TypedDict that declares a key the summary lacks fails the check
    class Wrong(RunSummary):
        not_a_metric: float

    with pytest.raises(AssertionError, match=r"missing \['not_a_metric'\]"):
        _conforms(smcbench.run(s).metrics, Wrong, "run")
