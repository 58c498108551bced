import csv
import os

import numpy as np
import pytest

import smcbench

PARAMS = {"controller.beta1": (0.5, 0.95, 4), "controller.beta2": [0.0, 0.1]}
SPECS = ["controller.beta1=0.5:0.95:4", "controller.beta2=0.0,0.1"]


def short():
    return smcbench.Scenario.default().replace({"duration": 0.3, "metrics.steady_from": 0.2})


def short_flags():
    return ["--set", "duration=0.3", "--set", "metrics.steady_from=0.2"]


def sorted_rows(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], sorted(rows[1:], key=lambda r: (int(r[0]), int(r[1])))


def assert_rows_equal(a, b):
    assert list(a.keys()) == list(b.keys())
    for k in a:
        x, y = np.asarray(a[k]), np.asarray(b[k])
        assert x.dtype == y.dtype, k
        if x.dtype.kind == "f":
            assert np.array_equal(x, y, equal_nan=True), k
        else:
            assert np.array_equal(x, y), k


def test_param_specs_are_the_cli_specs():
    assert smcbench.param_specs(PARAMS) == SPECS


def test_sweep_rows_equal_cli_results_csv(cli, tmp_path):
    cli("sweep", *short_flags(), "--param", SPECS[0], "--param", SPECS[1], "--seeds", 3,
        "--out", tmp_path / "cli")
    rows = smcbench.sweep(short(), PARAMS, seeds=3, out=tmp_path / "py")
    header, body = sorted_rows(tmp_path / "cli" / "results.csv")
    assert list(rows.keys()) == header
    assert rows.nrows == len(body) == 4 * 2 * 3
    assert list(rows["cell"]) == [int(r[0]) for r in body]
    assert list(rows["seed"]) == [int(r[1]) for r in body]
    for i, name in enumerate(header):
        col = rows[name]
        if col.dtype.kind == "f":
            want = np.array([float(r[i]) if r[i] != "" else np.nan for r in body])
            assert np.array_equal(col, want, equal_nan=True), name
        elif col.dtype == bool:
            assert list(col) == [r[i] == "true" for r in body], name
        elif col.dtype.kind == "U":
            assert list(col) == [r[i] for r in body], name
    # the same files as the CLI's, with the same rows
    assert sorted(os.listdir(tmp_path / "py")) == sorted(os.listdir(tmp_path / "cli"))
    assert sorted_rows(tmp_path / "py" / "results.csv") == (header, body)
    assert (tmp_path / "py" / "cells.csv").read_text() == (tmp_path / "cli" / "cells.csv").read_text()


def test_sweep_without_out_equals_sweep_with_out(tmp_path):
    a = smcbench.sweep(short(), PARAMS, seeds=2)
    b = smcbench.sweep(short(), PARAMS, seeds=2, out=tmp_path)
    assert_rows_equal(a, b)
    assert a.report["out"] is None and b.report["out"] == str(tmp_path)


def test_sweep_out_resumes_without_rerunning(tmp_path):
    first = smcbench.sweep(short(), PARAMS, seeds=2, out=tmp_path)
    again = smcbench.sweep(short(), PARAMS, seeds=2, out=tmp_path)
    assert first.report["ran"] == 16 and again.report["ran"] == 0 and again.report["already"] == 16
    assert_rows_equal(first, again)


def test_sweep_resumes_a_shard_to_the_full_grid(tmp_path):
    part = smcbench.sweep(short(), PARAMS, seeds=2, shard=(1, 3))
    assert part.nrows == len([i for i in range(16) if i % 3 == 0])
    full = smcbench.sweep(short(), PARAMS, seeds=2)
    ids = full["cell"] * 2 + (full["seed"] - full["seed"].min())
    mask = ids % 3 == 0
    assert_rows_equal(part, {k: v[mask] for k, v in full.items()})


def test_sweep_rows_do_not_depend_on_threads():
    assert_rows_equal(
        smcbench.sweep(short(), PARAMS, seeds=2, threads=1),
        smcbench.sweep(short(), PARAMS, seeds=2, threads=2),
    )


def test_sweep_text_parameter_is_a_str_column():
    rows = smcbench.sweep(short(), {"controller.kind": ["tsm", "es-sosmc"]}, seeds=1)
    assert rows["controller.kind"].dtype.kind == "U"
    assert list(rows["controller"]) == ["tsm", "es-sosmc"]


def test_sweep_rows_to_arrow_and_pandas():
    rows = smcbench.sweep(short(), {"controller.beta2": [0.0, 0.1]}, seeds=1)
    pd = pytest.importorskip("pandas")
    assert isinstance(rows.to_pandas(), pd.DataFrame)
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        return
    assert rows.arrow.num_rows == 2


def test_dask_sweep_on_a_local_cluster_equals_the_local_sweep():
    distributed = pytest.importorskip("distributed")
    import smcbench.dask

    local = smcbench.sweep(short(), PARAMS, seeds=3)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        remote = smcbench.dask.sweep(client, short(), PARAMS, seeds=3, shards=5)
    assert_rows_equal(local, remote)
    assert remote.report["shards"] == 5
