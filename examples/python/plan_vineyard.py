#!/usr/bin/python3
"""Plans the 92-row vineyard and draws it with matplotlib: the boundary, the
headland, the rows, the lanes, and the plan coloured by steering mode
(reversing dashed). Prints the plan's summary, as `rowpilot plan` does.

    PYTHONPATH=build/ci/python python3 examples/python/plan_vineyard.py --out vineyard.png
"""

import argparse
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import rowpilot  # noqa: E402

HERE = pathlib.Path(__file__).resolve().parents[1]
MODE_COLOURS = {"counter-phase": "tab:blue", "crab": "tab:purple", "pivot": "tab:orange"}


def draw_polygon(ax, rings, **style):
    outer = rings[0]
    ax.fill(outer[:, 0], outer[:, 1], **style)
    for hole in rings[1:]:
        ax.fill(hole[:, 0], hole[:, 1], color="white")


def runs(samples, key):
    """[start, end) index ranges over which the samples' `key` columns stay the same."""
    values = np.stack([samples[k] for k in key], axis=1) if len(key) > 1 else samples[key[0]][:, None]
    change = np.flatnonzero(np.any(values[1:] != values[:-1], axis=1)) + 1
    edges = np.concatenate([[0], change, [len(samples)]])
    return list(zip(edges[:-1], edges[1:]))


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--field", default=HERE / "fields/jojos_vineyard.geojson")
    p.add_argument("--vehicle", default=HERE / "vehicles/paper_prototype.yaml")
    p.add_argument("--max-reverse-m", type=float, default=3.0)
    p.add_argument("--out", default="vineyard_plan.png", help="the drawing (.png, .svg or .pdf)")
    a = p.parse_args()

    vehicle = rowpilot.Vehicle.load(a.vehicle)
    field = rowpilot.Field.load(a.field, vehicle)
    print("planning %d lanes of '%s'" % (len(field.lane_ids), field.name), file=sys.stderr)
    plan = rowpilot.plan(field, max_reverse_m=a.max_reverse_m,
                         progress=lambda done, total: print("\r  lane %d / %d" % (done, total), end="", file=sys.stderr))
    print(file=sys.stderr)
    print(plan.report)

    fig, ax = plt.subplots(figsize=(12, 12))
    draw_polygon(ax, field.boundary.coordinates, color="0.93")
    for polygon in field.headland.coordinates:
        draw_polygon(ax, polygon, color="#d9ecd0")
    for obstacle in field.obstacles:
        draw_polygon(ax, obstacle.coordinates, color="0.4")
    for row in field.rows:
        xy = row.coordinates
        ax.plot(xy[:, 0], xy[:, 1], color="tab:green", lw=1.5, alpha=0.6)
    for lane in field.lanes:
        xy = lane.coordinates
        ax.plot(xy[:, 0], xy[:, 1], color="0.6", lw=0.5, ls=":")
    s = plan.to_numpy()
    for start, end in runs(s, ("mode", "direction")):
        end = min(end + 1, len(s))  # join the runs
        ax.plot(s["x_m"][start:end], s["y_m"][start:end], color=MODE_COLOURS.get(s["mode"][start], "k"), lw=1.0,
                ls="--" if s["direction"][start] == "reverse" else "-")
    for mode, colour in MODE_COLOURS.items():
        ax.plot([], [], color=colour, label=mode)
    ax.plot([], [], color="k", ls="--", label="reversing")
    ax.set_aspect("equal")
    ax.set_xlabel("east (m)")
    ax.set_ylabel("north (m)")
    r = plan.report
    ax.set_title("%s: %d lanes, %.0f s, %d stops" % (field.name, r.lanes_planned, r.duration_s, r.stops))
    ax.legend(loc="upper right")
    fig.savefig(a.out, dpi=120, bbox_inches="tight")
    print("wrote", a.out, file=sys.stderr)


if __name__ == "__main__":
    try:
        main()
    except rowpilot.Error as e:
        print("error:", e, file=sys.stderr)
        sys.exit(e.exit_code)
