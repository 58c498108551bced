"""smcbench.ScenarioError: a ValueError with the typed fields of the CLI's message."""

import pytest

import smcbench


def test_scenario_error_carries_key_value_allowed_origin_line(cli_error):
    s = smcbench.Scenario.default().replace({"controller.beta1": 2})
    with pytest.raises(smcbench.ScenarioError) as e:
        s.validate()
    assert isinstance(e.value, ValueError)
    assert str(e.value) == cli_error("run", "--set", "controller.beta1=2")
    assert e.value.key == "controller.beta1"
    assert e.value.value == "2"
    assert e.value.allowed == "[0, 1)"
    assert e.value.origin == "--set"
    assert e.value.line is None


def test_the_key_set_is_blamed_for_a_cross_key_rule(cli_error):
    # beta1 = 0 makes the default beta2 = 0.1 out of range: beta1 is the key set
    s = smcbench.Scenario.default().replace({"controller.beta1": 0})
    with pytest.raises(smcbench.ScenarioError) as e:
        s.validate()
    assert e.value.key == "controller.beta1"
    assert e.value.value == "0"
    assert str(e.value) == cli_error("run", "--set", "controller.beta1=0")


def test_a_file_error_names_its_line(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text("[plant]\n\nmass = -1\n")
    with pytest.raises(smcbench.ScenarioError) as e:
        smcbench.Scenario.from_toml(str(p))
    assert (e.value.key, e.value.line, e.value.value) == ("plant.mass", 3, "-1")
    assert e.value.origin == str(p)
