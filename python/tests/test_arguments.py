"""A bad argument's message names Python's keywords, never the CLI's flags: the library keeps
its messages in pieces that name its arguments, and the extension spells each as the keyword
of the call (``window``, ``params``, ``shard``), as the CLI spells it as its flag."""

import pathlib
import re

import pytest

import smcbench

RIG = pathlib.Path(__file__).resolve().parents[2] / "testdata" / "rig"
LOG = RIG / "rig-tsm.csv"
FORMAT = RIG / "log-format.toml"
FLAG = re.compile(r"--[a-z]")


def short():
    return smcbench.Scenario.default().replace({"duration": 0.3, "metrics.steady_from": 0.2})


def raises(call, *needles):
    with pytest.raises(ValueError) as e:
        call()
    text = str(e.value)
    assert not FLAG.search(text), text
    for n in needles:
        assert n in text, text


def test_identify_names_its_keywords():
    raises(
        lambda: smcbench.identify(LOG, 0.538, log_format=FORMAT, window=2e-4),
        "window = 0.0002 s is 2 samples at the 10000 Hz of",
        "(window >= 0.005 s at this rate)",
    )
    raises(
        lambda: smcbench.identify(LOG, 0.538, log_format=FORMAT, fix=["mass"]),
        "fix = mass: not a parameter (allowed: gain, lag",
    )
    raises(
        lambda: smcbench.identify(LOG, 0.538, log_format=FORMAT, fix=["delay"], delay_search=2),
        "fix = delay with delay_search: hold the delay or search it, not both",
    )


def test_log_columns_are_named_as_the_keyword():
    raises(lambda: smcbench.replay(LOG, columns={"q": "a"}), "columns: unknown signal 'q'")
    raises(
        lambda: smcbench.replay(LOG, columns={"u": "a", "u_sm": "b"}),
        "columns: both u= and u_sm= given",
    )
    raises(lambda: smcbench.replay(LOG, scale={"x": 0.0}), "scale: x = 0 is out of range")
    raises(
        lambda: smcbench.replay(LOG, columns={"t": "time_ms", "x": "nope", "u": "u_V"}),
        "no such column for x",
        "map it with columns = x=NAME",
    )
    # names with ',' or '=' are names: no text is composed on the way
    raises(lambda: smcbench.replay(LOG, columns={"t": "a,b=c"}), "column a,b=c")


def test_sweep_and_compare_name_their_keywords(tmp_path):
    raises(
        lambda: smcbench.sweep(short(), {"seed": [1, 2]}),
        "params = seed=1,2: the seed is not a grid key; use seeds = N",
        "and the scenario's seed",
    )
    raises(
        lambda: smcbench.sweep(short(), {"controller.beta1": [0.5, 0.9]}, shard=(3, 2)),
        "shard = 3/2: expected I/N with 1 <= I <= N",
    )
    raises(lambda: smcbench.compare(short(), []), "controllers: name at least one controller")
    # a directory with rows but no manifest: resumed, and refused
    (tmp_path / "results.csv").write_text("cell,seed\n")
    raises(
        lambda: smcbench.sweep(short(), {"controller.beta1": [0.5, 0.9]}, out=tmp_path),
        "resuming out: ",
        "manifest.json is missing",
        "choose another out",
    )
