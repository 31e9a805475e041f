"""The paper's Fig. 2 from Python, and a robustness sweep on a Dask cluster.

    pip install .            # from the checkout (or the wheel python/ci.sh builds)
    pip install matplotlib "dask[distributed]" pandas
    python examples/python/fig2_and_sweep.py --out out/python

Fig. 2: the equilibria of the paper's car against the steering angle on the low- and the
high-friction road, stable solid, unstable dashed, the folds (LP) labelled. The sweep: 40
seeded cars (mass, yaw inertia, friction, speed) with the MCS controller designed once on the
nominal car, run as Dask tasks on a local cluster of 2 worker processes, the same rows as the
local run and as `skidpad sweep` (checked here).
"""

import argparse
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import skidpad  # noqa: E402


def fig2(out: str) -> None:
    fig, axs = plt.subplots(1, 2, figsize=(9, 3.6))
    for road, color in (("lfr", "C0"), ("hfr", "C1")):
        b = skidpad.continuation(skidpad.Car.paper(road), window=(-0.06, 0.06))
        for ax, state in zip(axs, ("beta", "r")):
            y = b.state(state)
            start, labelled = 0, False
            for i in range(1, len(b) + 1):
                if i == len(b) or b.stable[i] != b.stable[start]:
                    seg = slice(start, min(i + 1, len(b)))
                    label = road.upper() if b.stable[start] and not labelled else None
                    labelled |= label is not None
                    ax.plot(b.param[seg], y[seg], color=color, ls="-" if b.stable[start] else "--", label=label)
                    start = i
            for p in b.special("LP"):
                ax.plot(p.param, p.state[state], "o", color="k", ms=4)
                ax.annotate(f"LP {p.param:+.4f}", (p.param, p.state[state]), fontsize=8,
                            textcoords="offset points", xytext=(4, -10))
        lps = [round(p.param, 6) for p in b.special("LP")]
        print(f"{road}: {len(b)} points, folds at delta = {lps}, {b.stats['newton_iterations']} Newton iterations")
    axs[0].set(xlabel="δ [rad]", ylabel="β [rad]", title="sideslip")
    axs[1].set(xlabel="δ [rad]", ylabel="r [rad/s]", title="yaw rate")
    axs[1].legend(loc="lower right")
    fig.suptitle("Fig. 2: equilibria of the paper's car (solid stable, dashed unstable)")
    fig.tight_layout()
    path = os.path.join(out, "fig2.png")
    fig.savefig(path, dpi=150)
    print("wrote", path)


def dask_sweep(out: str) -> None:
    vary = "mass=1200:1800,yaw_inertia=2400:3600,mu=0.7:1.3,speed=10:40"
    car = skidpad.Car.paper("lfr")
    kw = dict(samples=40, seed=2003, t_end=6.0, controller="mcs", design="nominal")
    local = skidpad.sweep(car, "step:0.03", vary, **kw)
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        print("dask.distributed not installed: local sweep only")
        df = local
    else:
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as lc, Client(lc) as client:
            df = skidpad.sweep(car, "step:0.03", vary, client=client, csv=os.path.join(out, "sweep.csv"), **kw)
        assert df.equals(local), "the Dask sweep differs from the local one"
        print("Dask sweep on 2 workers: identical to the local sweep")
    print(df["status"].value_counts().to_string())


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out/python")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    fig2(a.out)
    dask_sweep(a.out)
