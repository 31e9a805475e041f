"""Sweeps: local, on a Dask LocalCluster (2 worker processes), and the command line's CSV —
byte for byte the same."""

import pytest

import skidpad

VARY = "mass=1200:1800,yaw_inertia=2400:3600,mu=0.7:1.3,speed=10:40"


def _cli_csv(cli, tmp_path, *extra):
    import subprocess

    out = tmp_path / "cli.csv"
    args = [str(cli.exe), "sweep", "--road", "lfr", "--steer", "step:0.03", "--t-end", "3", "--vary", VARY,
            "--samples", "24", "--seed", "2003", "--csv", str(out), *extra]
    r = subprocess.run(args, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    return out.read_text()


def test_local_and_dask_sweeps_equal_the_cli(cli, tmp_path):
    distributed = pytest.importorskip("distributed")
    car = skidpad.Car.paper("lfr")
    kw = dict(samples=24, seed=2003, t_end=3.0, controller="mcs", design="nominal")
    local = skidpad.sweep(car, "step:0.03", VARY, csv=tmp_path / "local.csv", parquet=tmp_path / "l.parquet", **kw)
    assert len(local) == 24 and list(local["run"]) == list(range(24))
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as lc:
        with distributed.Client(lc) as client:
            remote = skidpad.sweep(car, "step:0.03", VARY, client=client, shards=5, csv=tmp_path / "dask.csv", **kw)
    a = (tmp_path / "local.csv").read_bytes()
    assert a == (tmp_path / "dask.csv").read_bytes()
    assert a.decode() == _cli_csv(cli, tmp_path, "--controller", "mcs", "--design", "nominal")
    assert remote.equals(local)
    import pandas as pd

    assert pd.read_parquet(tmp_path / "l.parquet").equals(local)


def test_sweep_errors():
    car = skidpad.Car.paper("lfr")
    with pytest.raises(skidpad.InvalidInputError, match="vary|expected"):
        skidpad.sweep(car, "step:0.03", "wheels=1:2:3")
    with pytest.raises(skidpad.InvalidInputError, match="dt"):
        skidpad.sweep(car, "step:0.03", "delta=0.01:0.02:2", dt=0.1)
    with pytest.raises(skidpad.InvalidInputError, match="nominal"):
        skidpad.sweep(car, "step:0.03", "delta=0.01:0.02:2", design="nominal")
