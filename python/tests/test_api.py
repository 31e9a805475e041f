"""The Python API against the command line's JSON for the same inputs, closed forms and the
package's own contracts (errors, pickling, pandas, plots)."""

import pickle
import subprocess
import threading
import time
import warnings

import numpy as np
import pytest

import skidpad
from skidpad import InvalidInputError, NumericalError, SkidpadError

# The low-friction car's folds (README, `skidpad continue --road lfr`).
LFR_FOLD = 0.015841341802151


def test_car_constructors_fields_and_validation(root):
    car = skidpad.Car.paper("lfr")
    assert (car.mass, car.speed, car.mu) == (1500.0, 20.0, 1.0)
    assert skidpad.Car(road="hfr") == skidpad.Car.paper("hfr")
    faster = car.replace(speed=25.0, mu=0.8)
    assert (faster.speed, faster.mu, car.speed) == (25.0, 0.8, 20.0)
    from_file = skidpad.Car.from_toml(root / "examples" / "vehicles" / "paper-lfr.toml")
    assert from_file.to_json() == car.to_json()
    assert pickle.loads(pickle.dumps(faster)) == faster
    assert car.actuator["model"] == "limited"
    cf, cr = car.cornering_stiffness()
    assert cf > 0 and cr > 0
    with pytest.raises(InvalidInputError, match="vehicle.mass"):
        car.replace(mass=-1.0)
    with pytest.raises(ValueError, match="wheels: not a car field"):
        car.replace(wheels=4)
    with pytest.raises(InvalidInputError, match="road"):
        skidpad.Car.paper("ice")
    with pytest.raises(InvalidInputError):
        skidpad.Car.from_toml(root / "does-not-exist.toml")


def test_continuation_equals_the_cli_and_the_folds(cli):
    car = skidpad.Car.paper("lfr")
    b = skidpad.continuation(car, window=(-0.1, 0.1))
    lps = b.special("LP")
    assert len(lps) == 2
    assert abs(lps[1].param - LFR_FOLD) < 1e-12 and abs(lps[0].param + LFR_FOLD) < 1e-12
    doc = cli("continue", "--road", "lfr", "--min", "-0.1", "--max", "0.1", "--json")
    pts = doc["points"]
    assert len(pts) == len(b)
    assert np.array_equal(b.param, [p["param"] for p in pts])
    assert np.array_equal(b.state("beta"), [p["state"]["beta"] for p in pts])
    assert np.array_equal(b.state("r"), [p["state"]["r"] for p in pts])
    assert np.array_equal(b.stable, [p["stable"] for p in pts])
    assert np.array_equal(b.eigenvalues.real, [[e[0] for e in p["eigenvalues"]] for p in pts])
    assert [sp.param for sp in b.special_points] == [sp["param"] for sp in doc["special_points"]]
    assert [sp.label for sp in b.special_points] == [sp["label"] for sp in doc["special_points"]]
    assert b.stop_reason == doc["stop_reason"]
    assert b.stats["newton_iterations"] > 0
    df = b.to_pandas()
    assert list(df.columns[:3]) == ["delta", "beta", "r"] and len(df) == len(b)
    # Another free parameter and a start away from straight-ahead driving.
    v = skidpad.continuation(car, param="speed", window=(5.0, 60.0), delta=0.01)
    assert v.param_name == "speed" and len(v) > 10
    with pytest.raises(InvalidInputError, match="window"):
        skidpad.continuation(car, window=(0.1, -0.1))
    with pytest.raises(InvalidInputError, match="param"):
        skidpad.continuation(car, param="mass")


def test_fold_curves_portrait_and_tests_equal_the_cli(cli):
    car = skidpad.Car.paper("lfr")
    curves = skidpad.fold_curves(car, "speed")
    doc = cli("map", "--road", "lfr", "--json")
    assert len(curves) == len(doc["curves"])
    for c, d in zip(curves, doc["curves"]):
        assert np.array_equal(c.params[:, 0], [p["params"]["delta"] for p in d["points"]])
        assert np.array_equal(c.params[:, 1], [p["params"]["speed"] for p in d["points"]])
    p = skidpad.portrait(car, 0.01, grid=20)
    d = cli("portrait", "--road", "lfr", "--delta", "0.01", "--grid", "20", "--json")
    assert p.basin_fraction == d["basin"]["fraction"]
    assert [e["type"] for e in p.equilibria] == [e["type"] for e in d["equilibria"]]
    assert p.basin.shape == (20, 20) and p.basin.mean() == pytest.approx(p.basin_fraction)
    iso = skidpad.iso4138(car)
    d = cli("test", "iso4138", "--road", "lfr", "--json")
    assert iso["understeer_gradient"] == d["understeer_gradient"] and iso["turns"] == d["turns"]
    assert iso["turns_arrays"]["a_y"].shape == (len(d["turns"]),)
    hfr = skidpad.Car.paper("hfr")
    step = skidpad.iso7401(hfr, controller="lqr")
    d = cli("test", "iso7401", "--road", "hfr", "--controller", "lqr", "--json")
    for x in (step, d):
        x["stats"].pop("wall_time_s")
    assert step == d
    assert skidpad.sine_with_dwell(hfr) == cli("test", "sine-dwell", "--road", "hfr", "--json")
    assert skidpad.sine_with_dwell(car)["benchmark"]["a"] is None


def test_simulate_equals_the_cli(cli):
    car = skidpad.Car.paper("lfr")
    for controller in ("none", "mcs", "pi", "lqr"):
        run = skidpad.simulate(car, "step:0.03", controller=controller, t_end=4.0)
        doc = cli("simulate", "--road", "lfr", "--steer", "step:0.03", "--controller", controller, "--json")
        # Equal but for the wall-clock time.
        for x in (run.doc, doc):
            x["stats"].pop("wall_time_s")
        assert run.doc == doc, controller
        assert np.array_equal(run.beta, doc["series"]["beta"])
        assert run.status == doc["status"]
    assert run.to_pandas().index.name == "t"
    # Steering as arrays: a ramp equals the program "ramp:0.02,0.5".
    t = np.array([0.0, 0.5, 4.0])
    d = np.array([0.0, 0.02, 0.02])
    a = skidpad.simulate(car, (t, d))
    b = skidpad.simulate(car, "ramp:0.02,0.5")
    assert a.final_state["r"] == pytest.approx(b.final_state["r"], rel=1e-9)
    # The untransformed plant's tuned C_e is reported as on the command line.
    u = skidpad.simulate(car, "step:0.02", controller="mcs", plant="untransformed", t_end=1.0)
    d = cli("simulate", "--road", "lfr", "--steer", "step:0.02", "--controller", "mcs", "--plant", "untransformed", "--t-end", "1", "--json")
    assert u.doc["c_e"] == d["c_e"] and u.doc["c_e_tuning"] == d["c_e_tuning"]
    # A numerical failure is a run with its status, not an exception.
    failed = skidpad.simulate(car, "step:0.03", max_steps=5)
    assert failed.status == "failed" and failed.failure
    with pytest.warns(UserWarning, match="plausible road-wheel angle"):
        skidpad.simulate(car, "step:0.7", t_end=0.1)


def test_bad_options_are_errors_naming_them():
    car = skidpad.Car.paper("lfr")
    for kwargs, needle in [
        ({"kp": 1.0}, "kp"),
        ({"controller": "pi", "alpha": 1e5}, "alpha"),
        ({"controller": "mcs", "t_end": -1.0}, "t_end"),
        ({"controller": "lqr", "lqr_q": [1.0, 2.0]}, "lqr_q"),
        ({"max_steer": 0.3}, "max_steer"),
        ({"controller": "autopilot"}, "controller"),
        ({"wheels": 4}, "wheels"),
    ]:
        with pytest.raises(InvalidInputError, match=needle):
            skidpad.simulate(car, "step:0.02", **kwargs)
    with pytest.raises(InvalidInputError, match="steer"):
        skidpad.simulate(car, "stp:0.1")
    with pytest.raises(InvalidInputError, match="steer"):
        skidpad.simulate(car, ([0.0, 1.0], [0.0]))
    assert issubclass(InvalidInputError, SkidpadError) and issubclass(InvalidInputError, ValueError)
    assert issubclass(NumericalError, SkidpadError)
    # An unstable reference for PI (beyond an oversteering car's critical speed): refused.
    over = car.replace(a_f=2.3, a_r=0.2, speed=60.0)
    with pytest.raises(InvalidInputError, match="critical speed"):
        skidpad.simulate(over, "step:0.005", controller="pi")


def test_plots(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    car = skidpad.Car.paper("lfr")
    ax = skidpad.continuation(car).plot()
    ax.figure.savefig(tmp_path / "branch.png")
    fig = skidpad.simulate(car, "step:0.03", controller="mcs").plot()
    fig.savefig(tmp_path / "run.png")
    skidpad.portrait(car, 0.01, grid=10).plot()
    assert (tmp_path / "branch.png").stat().st_size > 1000


def test_long_calls_release_the_gil():
    car = skidpad.Car.paper("lfr")
    ticks = []
    done = threading.Event()

    def ticker():
        while not done.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    th = threading.Thread(target=ticker)
    th.start()
    t0 = time.perf_counter()
    skidpad.portrait(car, 0.01, grid=60)
    t1 = time.perf_counter()
    done.set()
    th.join()
    inside = [t for t in ticks if t0 < t < t1]
    # The other thread ran while Rust worked (with the GIL held it could not tick at all).
    assert t1 - t0 > 0.05 and len(inside) > 5, (t1 - t0, len(inside))


def test_review_findings(cli):
    car = skidpad.Car.paper("lfr")
    # iso7401 with a given amplitude equals the command line's.
    got = skidpad.iso7401(car, amplitude=0.01)
    assert got["metrics"] == cli("test", "iso7401", "--road", "lfr", "--amplitude", "0.01", "--json")["metrics"]
    # A portrait without a stable equilibrium (past the fold) is a result.
    p = skidpad.portrait(car, 0.05, grid=8)
    assert p.stable_index is None and not p.basin.any()
    with pytest.raises(InvalidInputError, match="window"):
        skidpad.fold_curves(car, second="mu", window=(-1.0, 2.0))
    with pytest.raises(InvalidInputError, match="MCS"):
        skidpad.sweep(car, "step:0.03", "alpha=1:2:3")
    with pytest.raises(InvalidInputError, match="pi/2"):
        skidpad.sweep(car, "step:0.03", "delta=0:2:3")
    with pytest.raises(InvalidInputError, match="delta"):
        skidpad.continuation(car, delta=0.05)
    with pytest.raises(InvalidInputError, match="speed"):
        skidpad.continuation(car, param="speed", speed=30.0)
    # `at` defaults to where straight-ahead driving starts the branch, as on the command line.
    assert len(skidpad.continuation(car, param="speed", start=(0.0, 0.0))) > 10
    # Windows as lists or arrays; arrays writable; conversion errors are InvalidInputError.
    b = skidpad.continuation(car, window=np.array([-0.05, 0.05]))
    b.param *= 2.0
    with pytest.raises(InvalidInputError):
        skidpad.continuation("lfr")
    with pytest.raises(InvalidInputError):
        skidpad.portrait(car, 0.01, grid=40.5)
    with pytest.raises(InvalidInputError, match="shards"):
        skidpad.sweep(car, "step:0.03", "delta=0.01:0.02:2", client=object(), shards=0)
    # Cars compare by what they are, not by their label, and hash.
    assert skidpad.Car.paper("lfr").replace(name="mine") == car and len({car, car.replace(name="x")}) == 1
    assert b.special_points[0] != b.special_points[1]


def test_stability_region_and_tyres_equal_the_cli(cli, root):
    car = skidpad.Car.paper("lfr")
    reg = skidpad.stability_region(car, "speed", grid=9)
    d = cli("map", "--road", "lfr", "--grid", "9", "--json")["region"]
    for rows in (reg["rows"], d["rows"]):
        for r in rows:
            r["stats"].pop("wall_time_s")
    assert reg["rows"] == d["rows"] and reg["bounded_by"] == d["bounded_by"]
    assert reg["value"].shape == (9,) and np.isfinite(reg["upper_delta"]).any()
    # Tyres from keyword arguments: the paper's formula, and a .tir file.
    hfr = skidpad.Car.paper("hfr")
    stiff = car.replace(front=(10.0, 1.5, 3000.0, -1.0))
    assert stiff != car and stiff.cornering_stiffness()[0] == 10.0 * 1.5 * 3000.0
    tir = root / "examples" / "tyres" / "generic-205-55R16.tir"
    own = car.replace(front=str(tir), rear=str(tir))
    b = skidpad.continuation(own, window=(-0.2, 0.2))
    file_car = skidpad.Car.from_toml(root / "examples" / "vehicles" / "coupe-tir.toml")
    assert own.to_toml() is None and len(b) > 10
    with pytest.raises(InvalidInputError, match="front"):
        car.replace(front=(1.0, 2.0))
    with pytest.raises(InvalidInputError, match="front"):
        car.replace(front="/no/such.tir")
    assert hfr != car and file_car.mass > 0


def test_controller_objects():
    car = skidpad.Car.paper("lfr")
    a = skidpad.simulate(car, "step:0.03", controller=skidpad.Mcs(alpha=2e5, beta_w=5e3))
    b = skidpad.simulate(car, "step:0.03", controller="mcs", alpha=2e5, beta_w=5e3)
    assert a.series["beta"].tolist() == b.series["beta"].tolist()
    c = skidpad.simulate(car, "step:0.03", controller=skidpad.LQR(r=100.0, yaw_limit="none"))
    d = skidpad.simulate(car, "step:0.03", controller="lqr", lqr_r=100.0, yaw_limit="none")
    assert c.final_state == d.final_state and c.baseline["r"] == 100.0
    assert skidpad.simulate(car, "step:0.01", controller=None).controller == "none"
    with pytest.raises(InvalidInputError, match="kp"):
        skidpad.simulate(car, "step:0.03", controller=skidpad.PI(kp=0.2), kp=0.1)


def test_cycles_match_the_command_line(cli):
    car = skidpad.Car.paper("hfr")
    d = skidpad.cycles(car, window=(5.0, 40.0), max_points=20)
    cli = cli("cycles", "--road", "hfr", "--max", "40", "--max-points", "20", "--json")
    hopf = [s for s in d["equilibria"]["special_points"] if s["label"] == "H"]
    assert len(hopf) == 1
    assert hopf[0]["param"] == [s for s in cli["equilibria"]["special_points"] if s["label"] == "H"][0]["param"]
    (c,) = d["cycles"]
    assert c["hopf"]["l1"] > 0
    t = c["table"]
    assert len(t) == 20 and not t["stable"].any()
    assert np.array_equal(t["period"].to_numpy(), [p["period"] for p in cli["cycles"][0]["points"]])
    assert (t["speed"] < hopf[0]["param"] + 1e-9).all()
    with pytest.raises(InvalidInputError, match="gain"):
        skidpad.cycles(car, gain=-1.0)
    with pytest.raises(InvalidInputError, match="radius"):
        skidpad.cycles(car, radius=1.0)
    with pytest.raises(NumericalError, match="limit"):
        skidpad.cycles(car, radius=50.0)
