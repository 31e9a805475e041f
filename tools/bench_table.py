#!/usr/bin/env python3
"""The README's performance table from one `skidpad bench --json` document.

    skidpad bench --json > bench.json && python3 tools/bench_table.py bench.json

Times are the run's medians (and minima; a sweep is the median of its repetitions, each
listed), also in units of C, the libm calibration measured in the same run around each problem
(each figure over its own C); the targets are issue 15's.

The open-loop step's overhead target (≤ 1.15) is judged both ways: on `chained_ratio`, the time
over (RHS evaluations × the cost of one evaluation that waits for the last, as each Runge–Kutta
stage waits for the one before), the reading the README explains; and on `overhead_ratio`, over
evaluations free to overlap in the processor, as issue 15 words it. The latter measures the
right-hand side's own instruction-level parallelism (the chain alone, with no solver around it,
costs 1.55 times the overlapped evaluations on the car's model), not what the solver adds.
A ratio the bench could not trust (null in the JSON) is "unknown".
"""
import json
import sys

# problem name prefix -> (target in C or None, what else the target asks)
TARGETS = {
    "lfr_diagram": (1800, ""),
    "open_loop_step": (270, "overhead ≤ 1.15"),
    "mcs_step": (1500, ""),
    "fold_curves": (17000, ""),
}
SWEEP_TARGET = 9e6
OVERHEAD_TARGET = 1.15


def state(ratio):
    """The overhead verdict of one ratio (null in the JSON: one the bench could not trust)."""
    return "unknown" if ratio is None else ("met" if ratio <= OVERHEAD_TARGET else "not met")


def fmt_time(s):
    if s >= 1e-3:
        return f"{s * 1e3:.2f} ms"
    return f"{s * 1e6:.1f} µs"


def main(path):
    d = json.load(open(path))
    c = d["c_s"]
    load = d.get("load_average")
    # Documents from before per-problem C (session 13) have only the run's C.
    cs = [p.get("c_s", c) for p in d["problems"]] + [
        x for t in d["sweep"]["timings"] for x in t.get("repeats_c_s", [c])
    ]
    print(
        f"C = {c * 1e9:.1f} ns (median of {len(cs)} measurements, one around each problem and sweep, "
        f"{min(cs) * 1e9:.1f}–{max(cs) * 1e9:.1f} ns; each figure in C uses its own)"
        + (f", load averages {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} before the run" if load else "")
    )
    print()
    print("| problem | median (min) | median in C | target | RHS evals | bare RHS / ratio | chained RHS / ratio |")
    print("|---|---|---|---|---|---|---|")
    for p in d["problems"]:
        key = p["name"].split(" ")[0]
        target, extra = TARGETS.get(key, (None, ""))
        med_c = p.get("median_c", p["median_s"] / c)
        if target is None:
            verdict = "—"
        else:
            ok = med_c <= target
            verdict = f"≤ {target:,} C: {'met' if ok else 'not met'}".replace(",", " ")
            if extra:
                verdict += (
                    f"; {extra}: {state(p.get('chained_ratio'))} over the chained RHS / "
                    f"{state(p.get('overhead_ratio'))} over the bare RHS"
                )
        bare = (
            f"{p['bare_rhs_s'] * 1e9:.1f} ns / {p['overhead_ratio']:.2f}"
            if p.get("bare_rhs_s") and p.get("overhead_ratio")
            else "—"
        )
        chained = (
            f"{p['chained_rhs_s'] * 1e9:.1f} ns / {p['chained_ratio']:.2f}"
            if p.get("chained_rhs_s") and p.get("chained_ratio")
            else "—"
        )
        print(
            f"| {key} | {fmt_time(p['median_s'])} ({fmt_time(p['min_s'])}) | {med_c:,.0f} | {verdict} | "
            f"{p.get('rhs_evals') or '—'} | {bare} | {chained} |".replace(",", " ")
        )
    runs = d["sweep"]["runs"]
    for t in d["sweep"]["timings"]:
        w = t.get("wall_c", t["wall_s"] / c)
        verdict = "—"
        # The target is for 10⁴ runs on 2 threads.
        if t["threads"] == 2 and runs == 10_000:
            verdict = f"≤ 9·10⁶ C: {'met' if w <= SWEEP_TARGET else 'not met'}"
        each = ", ".join(f"{x:.3f}" for x in t.get("repeats_s", []))
        spread = f" (runs: {each} s)" if each else ""
        print(f"| sweep of {runs} MCS steps, {t['threads']} thread(s) | {t['wall_s']:.3f} s{spread} | {w:.3g} | {verdict} | | | |")


if __name__ == "__main__":
    main(sys.argv[1])
