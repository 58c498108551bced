import smcbench


def test_compare_equals_cli_compare_json_with_robustness(cli_json, tmp_path):
    got = smcbench.compare(smcbench.Scenario.default())
    want = cli_json("compare", "--json", "--out", tmp_path)
    assert got == want
    assert [f["id"] for f in got["findings"]] == [f["id"] for f in want["findings"]]
    assert got["robustness"], "robustness variants evaluated"


def test_compare_several_seeds_without_robustness_equals_cli(cli_json, tmp_path):
    got = smcbench.compare(
        smcbench.Scenario.default().replace({"seed": 4}), controllers=("tsm", "es-sosmc", "sosmc"),
        seeds=3, robustness=False,
    )
    want = cli_json(
        "compare", "--json", "--seed", 4, "--seeds", 3, "--no-robustness",
        "--controllers", "tsm,es-sosmc,sosmc", "--out", tmp_path,
    )
    assert got == want
    assert got["seeds"] == [4, 5, 6]
    assert got["robustness"] == []


def test_compare_threads_do_not_change_the_result():
    s = smcbench.Scenario.default().replace({"duration": 0.3, "metrics.steady_from": 0.2})
    one = smcbench.compare(s, seeds=4, robustness=False, threads=1)
    two = smcbench.compare(s, seeds=4, robustness=False, threads=2)
    assert one == two


def test_compare_accepts_a_python_controller():
    def relay(e, w):
        return -0.8 if e + w / 50.0 > 0 else 0.8

    s = smcbench.Scenario.default().replace({"duration": 0.2, "metrics.steady_from": 0.1})
    got = smcbench.compare(s, controllers=("tsm", "es-sosmc", relay), seeds=2, robustness=False)
    assert got["controllers"] == ["tsm", "es-sosmc", "relay"]
    assert got["runs"]["relay"]["energy"] > 0
    # the built-ins' numbers do not depend on the company they keep
    alone = smcbench.compare(s, controllers=("tsm", "es-sosmc"), seeds=2, robustness=False)
    assert got["runs"]["tsm"] == alone["runs"]["tsm"]
    assert got["findings"] == alone["findings"]
