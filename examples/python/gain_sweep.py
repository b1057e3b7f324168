#!/usr/bin/python3
"""Sweeps the 4WS tracker's two gains over the bench suite (pose noise 2 cm,
latency 50 ms, slip 5 %) and plots each scenario's cross-track error
against them; prints the best pair by the suite's mean rms.

    PYTHONPATH=build/ci/python python3 examples/python/gain_sweep.py --out gains.png
"""

import argparse
import itertools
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
    p.add_argument("--lateral", type=float, nargs="+", default=[0.5, 1.0, 2.0, 4.0, 8.0], help="k_lateral_1pm values")
    p.add_argument("--heading", type=float, nargs="+", default=[1.0, 2.0, 4.0], help="k_heading_1pm values")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--out", default="gain_sweep.png")
    a = p.parse_args()

    vehicle = rowpilot.Vehicle.load(a.vehicle)
    results = {}
    pairs = list(itertools.product(a.heading, a.lateral))
    for i, (kh, kl) in enumerate(pairs):
        print("\r  %d / %d: k_lateral %.2f, k_heading %.2f" % (i + 1, len(pairs), kl, kh), end="", file=sys.stderr)
        b = rowpilot.bench(vehicle, controllers=["4ws"], seed=a.seed, gains={"k_lateral_1pm": kl, "k_heading_1pm": kh})
        results[(kh, kl)] = b.to_numpy()
    print(file=sys.stderr)

    scenarios = list(results[pairs[0]]["scenario"])
    fig, axes = plt.subplots(1, len(scenarios), figsize=(4 * len(scenarios), 4), sharey=True)
    for ax, name in zip(np.atleast_1d(axes), scenarios):
        for kh in a.heading:
            rms = [100 * results[(kh, kl)]["cross_track_rms_m"][scenarios.index(name)] for kl in a.lateral]
            ax.plot(a.lateral, rms, marker="o", label="k_heading %.1f" % kh)
        ax.set_xscale("log")
        ax.set_xticks(a.lateral, ["%g" % k for k in a.lateral])
        ax.minorticks_off()
        ax.set_title(name)
        ax.set_xlabel("k_lateral (1/m)")
        ax.grid(True, alpha=0.3)
    np.atleast_1d(axes)[0].set_ylabel("cross-track rms (cm)")
    np.atleast_1d(axes)[0].legend()
    fig.suptitle("4WS tracker gains over the bench suite")
    fig.savefig(a.out, dpi=110, bbox_inches="tight")

    mean = {k: float(np.mean(v["cross_track_rms_m"])) for k, v in results.items()}
    finished = {k: bool(np.all(v["finished"])) for k, v in results.items()}
    best = min((k for k in mean if finished[k]), key=mean.get, default=None)
    print("k_heading  k_lateral  mean xt rms (cm)  finished")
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
