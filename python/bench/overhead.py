"""The cost of a call from Python against the Rust figure, measured side by side in one run:
the LFR diagram (delta in [-0.1, 0.1], both folds) from `skidpad.continuation` (Rust work,
the packed result, the NumPy views and the special points), against `skidpad bench --json`'s
`lfr_diagram` and the libm calibration C printed by the same bench.

    python python/bench/overhead.py [--bin target/release/skidpad] [--repeats 2000]
"""

import argparse
import json
import statistics
import subprocess
import time

import skidpad


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default="target/release/skidpad")
    ap.add_argument("--repeats", type=int, default=2000)
    a = ap.parse_args()
    bench = json.loads(subprocess.run([a.bin, "bench", "--json"], capture_output=True, text=True, check=True).stdout)
    rust = next(p for p in bench["problems"] if p["name"].startswith("lfr_diagram"))
    car = skidpad.Car.paper("lfr")
    for _ in range(200):
        skidpad.continuation(car, window=(-0.1, 0.1))
    samples = []
    for _ in range(a.repeats // 20):
        t = time.perf_counter()
        for _ in range(20):
            skidpad.continuation(car, window=(-0.1, 0.1))
        samples.append((time.perf_counter() - t) / 20)
    py = statistics.median(samples)
    rust_s = rust["median_s"]
    c = bench.get("c_s")
    print(f"Rust bench lfr_diagram (median): {rust_s * 1e3:.4f} ms" + (f" = {rust_s / c:.0f} C" if c else ""))
    print(f"Python skidpad.continuation (median of {len(samples)} batches of 20): {py * 1e3:.4f} ms" + (f" = {py / c:.0f} C" if c else ""))
    print(f"ratio Python / Rust: {py / rust_s:.3f} (target ≤ 1.5)")


if __name__ == "__main__":
    main()
