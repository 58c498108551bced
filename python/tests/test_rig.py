"""replay and identify from Python: the CLI's numbers on the same data, from a path, a
DataFrame or a dict of arrays; the formats labs record (.mat, Parquet, HDF5) through pandas
and scipy; the identified scenario by the CLI's rule."""

import json
import pathlib

import numpy as np
import pandas as pd
import pytest
import scipy.io

import smcbench

RIG = pathlib.Path(__file__).resolve().parents[2] / "testdata" / "rig"
LOGS = [RIG / "rig-tsm.csv", RIG / "rig-es-sosmc.csv"]
FORMAT = RIG / "log-format.toml"
COLUMNS = {"t": "time_ms", "x": "pos_mm", "u": "u_V"}
SCALE = {"t": 1e-3, "x": 1e-3}
# the quick fit: the gain and the gravity residual, the rest held
QUICK = ("lag", "coulomb", "viscous", "cogging")


def frames():
    # pandas' parse of these decimals is the correctly rounded one, as the CLI's (the
    # equality tests below would see a last-bit difference)
    return [pd.read_csv(p) for p in LOGS]


def without_origin(summary):
    s = json.loads(json.dumps(summary))
    for log in s["logs"]:
        log.pop("log")
    return s


def test_replay_of_the_shipped_logs_equals_the_cli(cli_json):
    want = cli_json("replay", *LOGS, "--log-format", FORMAT, "--json")
    r = smcbench.replay([str(p) for p in LOGS], log_format=FORMAT)
    assert r.summary == want
    assert [f["status"] for f in r.findings] == [f["status"] for f in want["findings"]]
    # the arrays: the logged position in m, the time from 0 in s, the simulation beside it
    log = r.logs[0]
    assert log["t"][1] == pytest.approx(1e-4) and log["x"].dtype == np.float64
    assert log["x"][1] == 0.0566e-3 and len(log["simulation_x"]) == len(log["x"]) == 10_000


def test_replay_of_dataframes_and_of_dicts_equals_the_files(cli_json):
    want = without_origin(cli_json("replay", *LOGS, "--log-format", FORMAT, "--json"))
    r = smcbench.replay(frames(), columns=COLUMNS, scale=SCALE)
    assert without_origin(r.summary) == want
    assert r.summary["logs"][0]["log"] == "log 1 (pandas DataFrame)"
    dicts = [{c: df[c].to_numpy() for c in df.columns} for df in frames()]
    assert without_origin(smcbench.replay(dicts, columns=COLUMNS, scale=SCALE).summary) == want
    # one log alone is a log, not a sequence of columns
    one = smcbench.replay(frames()[0], columns=COLUMNS, scale=SCALE)
    assert len(one.logs) == 1 and one.findings is None


def test_a_bad_log_in_memory_names_the_row_and_the_column():
    df = frames()[0]
    df.loc[7, "pos_mm"] = np.nan
    with pytest.raises(ValueError, match=r"log 1 \(pandas DataFrame\) row 7 column pos_mm: not a finite number"):
        smcbench.replay(df, columns=COLUMNS, scale=SCALE)
    df = frames()[0]
    df.loc[5, "time_ms"] = df.loc[4, "time_ms"]
    with pytest.raises(ValueError, match=r"row 5 column time_ms: time does not increase .* on row 4"):
        smcbench.replay(df, columns=COLUMNS, scale=SCALE)
    with pytest.raises(ValueError, match=r'no such column for x: "pos" \(the log has: time_ms, pos_mm, u_V\)'):
        smcbench.replay(frames()[0], columns={"t": "time_ms", "x": "pos", "u": "u_V"})
    with pytest.raises(ValueError, match=r"the columns differ in length"):
        smcbench.replay({"t": [0.0, 1e-4, 2e-4], "x_meas": [0.0, 0.0], "u_sm": [0.8] * 3})
    with pytest.raises(TypeError, match="allowed a path, a DataFrame or a mapping"):
        smcbench.replay([42])
    with pytest.raises(TypeError, match="log_format: give a"):
        smcbench.replay(LOGS, log_format=FORMAT, columns=COLUMNS)
    with pytest.raises(ValueError, match="controllers: 1 given for 2 logs"):
        smcbench.replay(LOGS, log_format=FORMAT, controllers=["tsm"])


def test_identify_equals_the_cli_and_its_scenario_follows_the_cli_rule(cli_json, tmp_path):
    # the transient of the TSM log (0.3 s), for a quick fit: the CLI on the file, Python on
    # the DataFrame
    df = frames()[0].iloc[:3000]
    df.to_csv(tmp_path / "tsm.csv", index=False)
    args = ["identify", tmp_path / "tsm.csv", "--log-format", FORMAT, "--mass", "0.538"]
    args += ["--fix", ",".join(QUICK), "--retune-feedforward", "--json", "--out", tmp_path / "id"]
    want = cli_json(*args)
    kw = dict(columns=COLUMNS, scale=SCALE, fix=QUICK)
    retuned = smcbench.identify(df, 0.538, retune_feedforward=True, **kw)
    got = json.loads(json.dumps(retuned.summary))
    for d in (got, want):
        for f in d["fits"]:
            f.pop("log")
    assert got == want
    ff = retuned.summary["feedforward"]
    # the rig pushes down: its u_gr was tuned for K = 3.28, the coil has 3.0 (held lag and
    # friction at the defaults bias the quick fit, so only the sign is checked)
    assert ff["current"] == 1.61 and ff["residual"] < -0.2 and ff["cancelling"] > 1.61
    # retuned: the scenario of identify --retune-feedforward, its comment lines too
    s = retuned.scenario
    assert s.get("plant.gravity_compensation") == ff["cancelling"]
    assert s == smcbench.Scenario.from_toml(tmp_path / "id" / "identified.toml")
    toml = (tmp_path / "id" / "identified.toml").read_text()
    header = []
    for line in toml.splitlines()[1:]:
        if not line.startswith("#"):
            break
        header.append(line)
    assert [f"# {c}" for c in retuned.comments] == header and len(header) == 1
    # kept as the rig had it, the cancelling value named in the comment
    kept = smcbench.identify(df, 0.538, **kw)
    assert kept.scenario.get("plant.gravity_compensation") == 1.61
    assert "cancels it" in kept.comments[0] and "asked to retune the feed-forward" in kept.comments[0]
    # the fits as arrays: residual = measured - fitted, in m
    fit = kept.fits[0]
    assert np.array_equal(fit["residual"], fit["measured"] - fit["fitted"])
    assert len(fit["measured"]) == 3000 and np.std(fit["residual"]) < 1e-4


def test_the_second_pass_is_the_cli_refine_window():
    # refine_window as --refine-window: 0 is the first pass alone (0.1-s windows), the
    # default 1 s a second pass (the 0.3-s log is one window); shorter than window refused
    df = frames()[0].iloc[:3000]
    first = smcbench.identify(df, 0.538, refine_window=0, columns=COLUMNS, scale=SCALE).summary
    second = smcbench.identify(df, 0.538, columns=COLUMNS, scale=SCALE).summary
    assert (first["window"], first["windows"]) == (0.1, 3)
    assert (second["window"], second["windows"]) == (1.0, 1)
    lag = [s["parameters"][1]["std_error"] for s in (first, second)]
    assert lag[1] < lag[0]
    # with the lag and the friction held at the paper's values (the rig has others) the
    # model drifts off the log over a long window: the second pass is dropped, and says so
    kw = dict(columns=COLUMNS, scale=SCALE, fix=QUICK)
    held = smcbench.identify(df, 0.538, **kw).summary
    assert held["window"] == 0.1
    assert any(w.startswith("the second pass over 1 s windows fits worse") for w in held["warnings"])
    # the cogging period searched as --cogging-period-search MIN:MAX:N: one fit per period,
    # the smallest residual kept
    searched = smcbench.identify(df, 0.538, cogging_period_search=(0.008, 0.012, 3), **kw).summary
    assert [p for p, _ in searched["cogging_period_search"]] == pytest.approx([0.008, 0.01, 0.012], rel=1e-12)
    best = min(searched["cogging_period_search"], key=lambda c: c[1])
    assert searched["cogging_period"] == best[0]
    for bad in [(0.012, 0.008, 3), (0.008, 0.012, 1)]:
        with pytest.raises(ValueError, match=r"cogging_period_search = .*expected \(MIN, MAX, N\)"):
            smcbench.identify(df, 0.538, cogging_period_search=bad, **kw)
    with pytest.raises(TypeError, match="cogging_period_search: a \\(MIN, MAX, N\\) tuple"):
        smcbench.identify(df, 0.538, cogging_period_search="0.008:0.012:3", **kw)
    with pytest.raises(ValueError, match=r"refine_window = 0.05 is out of range: allowed 0 \(no second pass\) or >= window \(0.1 s\)"):
        smcbench.identify(df, 0.538, refine_window=0.05, **kw)


def test_an_undetermined_fit_has_no_scenario_unless_allowed():
    steady = frames()[0].iloc[6000:]
    id = smcbench.identify(steady, 0.538, columns=COLUMNS, scale=SCALE, fix=QUICK)
    assert id.summary["undetermined"] == ["gain", "gravity_residual"]
    with pytest.raises(ValueError, match="not determined by the data: gain, gravity_residual.*allow_undetermined=True"):
        _ = id.scenario
    allowed = smcbench.identify(
        steady, 0.538, columns=COLUMNS, scale=SCALE, fix=QUICK, allow_undetermined=True
    )
    assert allowed.scenario.get("plant.gain") == allowed.summary["parameters"][0]["value"]
    assert allowed.comments[0].startswith("WARNING: not determined by the data")
    held = smcbench.identify(
        frames()[0].iloc[:3000], 0.538, columns=COLUMNS, scale=SCALE,
        fix=QUICK + ("gravity_residual",), retune_feedforward=True,
    )
    with pytest.raises(ValueError, match="the gravity residual is held"):
        _ = held.scenario


def test_the_formats_labs_record_read_into_replay(tmp_path):
    """.mat (scipy.io), Parquet and HDF5 (pandas) logs, written here, replay as the CSV."""
    df = frames()[0]
    want = without_origin(smcbench.replay(df, columns=COLUMNS, scale=SCALE).summary)

    # MATLAB: one variable per column (as Simulink's "To Workspace" blocks log them)
    scipy.io.savemat(tmp_path / "rig.mat", {c: df[c].to_numpy() for c in df.columns})
    mat = scipy.io.loadmat(tmp_path / "rig.mat", squeeze_me=True)
    got = smcbench.replay({k: v for k, v in mat.items() if not k.startswith("__")}, columns=COLUMNS, scale=SCALE)
    assert without_origin(got.summary) == want

    df.to_parquet(tmp_path / "rig.parquet")
    got = smcbench.replay(pd.read_parquet(tmp_path / "rig.parquet"), columns=COLUMNS, scale=SCALE)
    assert without_origin(got.summary) == want

    df.to_hdf(tmp_path / "rig.h5", key="rig")
    got = smcbench.replay(pd.read_hdf(tmp_path / "rig.h5", "rig"), columns=COLUMNS, scale=SCALE)
    assert without_origin(got.summary) == want
