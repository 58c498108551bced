"""Bad input raises ValueError with the message the CLI prints (its line after the prefix)."""

import pytest

import smcbench


def message(excinfo):
    return str(excinfo.value)


def test_out_of_range_set_value_has_the_cli_message(cli_error):
    s = smcbench.Scenario.default().replace({"controller.beta1": 2})
    with pytest.raises(ValueError) as e:
        smcbench.run(s)
    assert message(e) == cli_error("run", "--set", "controller.beta1=2")
    with pytest.raises(ValueError) as e2:
        s.validate()
    assert message(e2) == message(e)


def test_non_finite_value_has_the_cli_message(cli_error):
    s = smcbench.Scenario.default().replace({"duration": float("inf")})
    with pytest.raises(ValueError) as e:
        s.validate()
    assert message(e) == cli_error("run", "--set", "duration=inf")


def test_unknown_key_is_refused_at_set_with_the_cli_message(cli_error):
    with pytest.raises(ValueError) as e:
        smcbench.Scenario.default().set("controller.nope", 1)
    assert message(e) == cli_error("run", "--set", "controller.nope=1")


def test_wrong_type_is_refused_at_set_with_the_cli_message(cli_error):
    with pytest.raises(ValueError) as e:
        smcbench.Scenario.default().set("duration", "abc")
    assert message(e) == cli_error("run", "--set", "duration=abc")


def test_bad_key_syntax_has_the_cli_message(cli_error):
    with pytest.raises(ValueError) as e:
        smcbench.Scenario.default().set("a.b.c", 1)
    assert message(e) == cli_error("run", "--set", "a.b.c=1")


def test_bad_scenario_file_has_the_cli_message_with_its_line(cli_error, tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text("duration = 1.0\n[controller]\nbeta1 = 1.5\n")
    with pytest.raises(ValueError) as e:
        smcbench.Scenario.from_toml(p)
    assert message(e) == cli_error("run", "--scenario", p)
    assert "line 3" in message(e)


def test_missing_scenario_file_is_an_os_error_with_the_cli_message(cli_error, tmp_path):
    p = tmp_path / "absent.toml"
    with pytest.raises(OSError) as e:
        smcbench.Scenario.from_toml(p)
    assert message(e) == cli_error("run", "--scenario", p)


def test_bad_sweep_param_has_the_cli_reason(cli_error, tmp_path):
    # the CLI refuses the spec at the flag (clap names flag and value), Python names the spec
    # as the grid's origin: the reason is one text
    reason = "n = 0 is out of range: allowed 1 ..= 1000000"
    with pytest.raises(ValueError) as e:
        smcbench.sweep(smcbench.Scenario.default(), ["controller.beta1=0.5:0.9:0"])
    assert message(e) == f"--param controller.beta1=0.5:0.9:0: {reason}"
    cli = cli_error("sweep", "--param", "controller.beta1=0.5:0.9:0", "--out", tmp_path)
    assert cli == f"invalid value 'controller.beta1=0.5:0.9:0' for '--param <KEY=SPEC>': {reason}"


def test_sweep_over_the_seed_is_one_message_spelled_by_each_skin(cli_error, tmp_path):
    with pytest.raises(ValueError) as e:
        smcbench.sweep(smcbench.Scenario.default(), {"seed": [1, 2]})
    # Python's keywords, the CLI's flags, the same message
    assert message(e) == (
        "params = seed=1,2: the seed is not a grid key; "
        "use seeds = N (seeds seed, seed+1, ...) and the scenario's seed"
    )
    assert cli_error("sweep", "--param", "seed=1,2", "--out", tmp_path) == (
        "--param seed=1,2: the seed is not a grid key; use --seeds N (seeds seed, seed+1, ...) and --seed"
    )


def test_compare_zero_seeds_has_the_cli_message(cli_error, tmp_path):
    with pytest.raises(ValueError) as e:
        smcbench.compare(smcbench.Scenario.default(), seeds=0)
    # the library names the argument (`seeds`); only the CLI spells it as its flag (`--seeds`)
    assert message(e).startswith("seeds = 0 is out of range")
    assert "--" + message(e) == cli_error("compare", "--seeds", 0, "--out", tmp_path)


def test_design_ratio_out_of_range_names_the_argument_and_the_cli_its_flag(cli_error):
    with pytest.raises(ValueError) as e:
        smcbench.design(d_over_u=1.5)
    assert message(e).startswith("d_over_u = 1.5 is out of range: allowed ")
    assert message(e).replace("d_over_u", "--ratio", 1) == cli_error("design", "--ratio", 1.5)


def test_an_empty_or_repeated_controller_list_names_the_argument(cli_error, tmp_path):
    with pytest.raises(ValueError) as e:
        smcbench.compare(smcbench.Scenario.default(), controllers=["tsm", "tsm"])
    assert message(e) == "controllers: tsm is listed twice"
    assert "--" + message(e) == cli_error("compare", "--controllers", "tsm,tsm", "--out", tmp_path)


def test_chatter_bad_lag_has_the_cli_message(cli_error):
    with pytest.raises(ValueError) as e:
        smcbench.chatter(0.85, 0.3, -1.0)
    # the library names the argument (`lag`); only the CLI spells it as its flag (`--lag`)
    assert "--" + message(e) == cli_error("chatter", "--beta1", 0.85, "--beta2", 0.3, "--lag", -1)


def test_unknown_controller_is_a_value_error_naming_the_choices():
    with pytest.raises(ValueError, match="controller nope: allowed tsm, sosmc, es-sosmc"):
        smcbench.run(smcbench.Scenario.default(), controller="nope")
    with pytest.raises(ValueError, match="controller nope"):
        smcbench.Controller("nope")


def test_custom_controller_named_like_a_builtin_is_refused():
    with pytest.raises(ValueError, match="custom controller name `tsm`"):
        smcbench.compare(smcbench.Scenario.default(), controllers=("es-sosmc", ("tsm", lambda e, w: 0.0)))
