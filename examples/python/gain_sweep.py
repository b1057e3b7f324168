#!/usr/bin/python3
"""Sweeps the 4WS tracker's two gains over the benchmark's scenarios (the
base condition: 2 cm pose noise, 50 ms latency, tyres, over several seeds)
and plots each scenario's median 95th-percentile cross-track error, with its
95 % interval, against them; prints the best pair by the scenarios' mean.

    PYTHONPATH=build/ci/python python3 examples/python/gain_sweep.py --out gains.png
"""

import argparse
import itertools
import os
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import rowpilot  # noqa: E402

HERE = pathlib.Path(__file__).resolve().parents[1]


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--vehicle", default=HERE / "vehicles/paper_prototype.yaml")
    p.add_argument("--lateral", type=float, nargs="+", default=[0.25, 0.5, 1.0, 2.0], help="k_lateral_1pm values")
    p.add_argument("--heading", type=float, nargs="+", default=[0.25, 0.5, 1.0, 2.0], help="k_heading_1pm values")
    p.add_argument("--seeds", type=int, default=5, help="seeds per scenario and pair")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--out", default="gain_sweep.png")
    a = p.parse_args()

    vehicle = rowpilot.Vehicle.load(a.vehicle)
    results = {}
    pairs = list(itertools.product(a.heading, a.lateral))
    for i, (kh, kl) in enumerate(pairs):
        print("\r  %d / %d: k_lateral %.2f, k_heading %.2f" % (i + 1, len(pairs), kl, kh), end="", file=sys.stderr)
        b = rowpilot.bench(vehicle, controllers=["4ws"], seed=a.seed, seeds=a.seeds, jobs=os.cpu_count() or 1,
                           gains={"k_lateral_1pm": kl, "k_heading_1pm": kh})
        results[(kh, kl)] = b.cells
    print(file=sys.stderr)

    scenarios = [c["scenario"] for c in results[pairs[0]]]
    fig, axes = plt.subplots(1, len(scenarios), figsize=(4 * len(scenarios), 4), sharey=True)
    for ax, k in zip(np.atleast_1d(axes), range(len(scenarios))):
        for kh in a.heading:
            cells = [results[(kh, kl)][k]["cross_track_p95_m"] for kl in a.lateral]
            median = np.array([100 * c["median"] for c in cells])
            low = median - np.array([100 * c["ci95"][0] for c in cells])
            high = np.array([100 * c["ci95"][1] for c in cells]) - median
            ax.errorbar(a.lateral, median, yerr=[low, high], marker="o", capsize=3, label="k_heading %g 1/m" % kh)
        ax.set_xscale("log")
        ax.set_xticks(a.lateral, ["%g" % x for x in a.lateral])
        ax.minorticks_off()
        ax.set_title(scenarios[k])
        ax.set_xlabel("k_lateral (1/m)")
        ax.grid(True, alpha=0.3)
    np.atleast_1d(axes)[0].set_ylabel("cross-track p95, median of %d seeds (cm)" % a.seeds)
    np.atleast_1d(axes)[0].legend()
    fig.suptitle("4WS tracker gains over the benchmark's scenarios (bars: 95 % interval of the median)")
    fig.savefig(a.out, dpi=110, bbox_inches="tight")

    mean = {k: float(np.mean([c["cross_track_p95_m"]["median"] for c in v])) for k, v in results.items()}
    finished = {k: all(c["finished"] == len(c["runs"]) for c in v) for k, v in results.items()}
    best = min((k for k in mean if finished[k]), key=mean.get, default=None)
    print("k_heading  k_lateral  mean xt p95 (cm)  finished")
    for (kh, kl), m in sorted(mean.items()):
        print("%9.2f  %9.2f  %16.2f  %s" % (kh, kl, 100 * m, "yes" if finished[(kh, kl)] else "NO"))
    if best:
        print("best: k_heading %.2f, k_lateral %.2f: %.2f cm" % (best[0], best[1], 100 * mean[best]))
    print("wrote", a.out, file=sys.stderr)


if __name__ == "__main__":
    try:
        main()
    except rowpilot.Error as e:
        print("error:", e, file=sys.stderr)
        sys.exit(e.exit_code)
