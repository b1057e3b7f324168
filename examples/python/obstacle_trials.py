#!/usr/bin/python3
"""Obstacles that appear ahead of the robot while it drives a field, in
closed-loop simulation: each appears on the plan at a random distance ahead
of the robot's footprint (beyond the braking distance plus the margin), a
disc of random size up to --offset (0.25 m) off the path, and is cleared
once the robot has stood before it for 3 s. With --dodge the robot dodges
an obstacle in a lane where the lane leaves room (the field's rows checked)
and takes a new way round one on a headland turn or a transit.
Prints the clearance the robot kept from each, the stops and dodges, and
the lanes it completed, and draws where each obstacle stood.

    PYTHONPATH=build/ci/python python3 examples/python/obstacle_trials.py --appearances 200 --out obstacles.png
    PYTHONPATH=build/ci/python python3 examples/python/obstacle_trials.py --dodge --offset 0.6 --out dodges.png
"""

import argparse
import math
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import rowpilot  # noqa: E402

HERE = pathlib.Path(__file__).resolve().parents[1]


def clearance(pose, length, width, centre, radius):
    """The body rectangle's distance to a disc (0 when they touch)."""
    x, y, yaw = pose
    dx, dy = centre[0] - x, centre[1] - y
    bx, by = math.cos(yaw) * dx + math.sin(yaw) * dy, -math.sin(yaw) * dx + math.cos(yaw) * dy
    ox, oy = max(abs(bx) - length / 2, 0.0), max(abs(by) - width / 2, 0.0)
    return max(math.hypot(ox, oy) - radius, 0.0)


class Trials:
    """The obstacles(t, x, y, yaw) function: one obstacle at a time, ahead of the robot."""

    def __init__(self, plan, vehicle, count, rng, margin, braking, spacing, offset):
        self.s = plan.to_numpy()
        self.xy = np.stack([self.s["x_m"], self.s["y_m"]], axis=1)
        self.length, self.width = vehicle.footprint_length_m, vehicle.footprint_width_m
        self.count, self.rng, self.margin, self.braking, self.spacing, self.offset = count, rng, margin, braking, spacing, offset
        self.i = 0  # the robot's nearest sample, searched forward
        self.standing = None  # the obstacle out now: dict
        self.done = []
        self.moved_m, self.last, self.still_since = 0.0, None, 0.0

    def nearest(self, x, y):
        window = self.xy[self.i:self.i + 400]
        self.i += int(np.argmin(np.hypot(window[:, 0] - x, window[:, 1] - y)))
        return self.i

    def __call__(self, t, x, y, yaw):
        if self.last is not None:
            step = math.hypot(x - self.last[0], y - self.last[1])
            if step > 1e-4 or abs(math.remainder(yaw - self.last[2], math.tau)) > 1e-4:  # driving or pivoting
                self.moved_m += step
                self.still_since = t
        self.last = (x, y, yaw)
        i = self.nearest(x, y)
        o = self.standing
        if o is not None:
            now = clearance((x, y, yaw), self.length, self.width, o["centre"], o["radius"])
            o["least"] = min(o["least"], now)
            # Standing (not driving, not pivoting) for 3 s within reach of it: held for it, not for a re-steer.
            near = now < self.margin + 0.25 or o["s"] - self.s["s_m"][i] < self.length / 2 + o["radius"] + self.margin + 0.5
            stood = t - self.still_since > 3.0 and near
            passed = self.s["s_m"][i] > o["s"] + 3.0
            if stood or passed:
                o["stopped"], o["stop"] = stood, (x, y)
                self.done.append(o)
                self.standing = None
                self.moved_at_clear = self.moved_m
                return ["clear %s" % o["id"]]
            return None
        if len(self.done) >= self.count or self.moved_m < getattr(self, "moved_at_clear", 0.0) + self.spacing:
            return None
        gap = self.margin + self.braking + 0.2 + 6.0 * self.rng.random()
        radius = 0.05 + 0.35 * self.rng.random()
        target = self.s["s_m"][i] + self.length / 2 + gap + radius
        j = int(np.searchsorted(self.s["s_m"], target))
        if j >= len(self.s) - 1:
            return None
        heading = self.s["heading_rad"][j]
        offset = 2.0 * self.offset * (self.rng.random() - 0.5)
        centre = (self.s["x_m"][j] - math.sin(heading) * offset, self.s["y_m"][j] + math.cos(heading) * offset)
        oid = "o%d" % len(self.done)
        # On the path: the plan's footprint comes within the margin of it somewhere near.
        near = range(max(j - 100, 0), min(j + 100, len(self.s)))
        on_path = min(clearance((self.s["x_m"][k], self.s["y_m"][k], self.s["heading_rad"][k]), self.length, self.width, centre, radius)
                      for k in near) < self.margin
        self.standing = {"id": oid, "centre": centre, "radius": radius, "gap": gap, "s": self.s["s_m"][j], "least": math.inf,
                         "moved_at": self.moved_m, "t": t, "on_path": on_path, "lane": self.s["kind"][j] == "lane"}
        return ["disc %s %.4f %.4f %.4f" % (oid, centre[0], centre[1], radius)]


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--field", default=HERE / "fields/jojos_vineyard.geojson")
    p.add_argument("--plan", help="a trajectory JSON to drive instead of planning --field")
    p.add_argument("--vehicle", default=HERE / "vehicles/paper_prototype.yaml")
    p.add_argument("--appearances", type=int, default=200)
    p.add_argument("--spacing", type=float, help="metres driven between one obstacle's clearing and the next "
                   "(default: the plan's length shared out between the appearances)")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--noise", type=float, default=0.01, help="white pose noise, m")
    p.add_argument("--offset", type=float, default=0.25, help="largest distance of an obstacle's centre from the path, m")
    p.add_argument("--dodge", action="store_true", help="dodge obstacles in lanes where the lane leaves room (on --field)")
    p.add_argument("--out", default="obstacle_trials.png", help="the drawing (.png, .svg or .pdf)")
    a = p.parse_args()

    vehicle = rowpilot.Vehicle.load(a.vehicle)
    field = rowpilot.Field.load(a.field, vehicle) if a.dodge or not a.plan else None
    if a.plan:
        plan = rowpilot.Trajectory.load(a.plan)
    else:
        print("planning %d lanes of '%s'" % (len(field.lane_ids), field.name), file=sys.stderr)
        plan = rowpilot.plan(field)
    margin = vehicle.obstacle_margin_m
    # The braking distance at the plan's top speed, with the motors' lag (docs/tracker.md).
    top = float(np.max(plan.to_numpy()["speed_mps"]))
    braking = vehicle.braking_distance_m(top)
    spacing = a.spacing if a.spacing is not None else max(plan.length_m / (a.appearances + 1) - 10.0, 1.0)
    trials = Trials(plan, vehicle, a.appearances, np.random.default_rng(a.seed), margin, braking, spacing, a.offset)
    print("driving with obstacles ahead (%.2f m margin, %.2f m braking distance at %.2f m/s%s)" %
          (margin, braking, top, ", dodging in lanes" if a.dodge else ""), file=sys.stderr)
    run = rowpilot.track(plan, vehicle, noise=a.noise, seed=a.seed, obstacles=trials, time_limit_factor=20.0,
                         field=field if a.dodge else None)

    done = trials.done
    stopped = [o for o in done if o["stopped"]]
    dodged = [o for o in done if not o["stopped"] and o["on_path"]]
    least = np.array([o["least"] for o in stopped]) if stopped else np.zeros(0)
    o = run.obstacles
    print("appearances: %d (%d reported, %d refused); stopped before %d, went round %d on the path, passed %d beside it" %
          (len(done), o["reported"], o["refused"], len(stopped), len(dodged), len(done) - len(stopped) - len(dodged)))
    print("collisions: %d steps touching an obstacle; %d inside the braking distance" % (o["collision_steps"], o["too_close"]))
    if len(least):
        print("clearance at the stop: min %.3f m, median %.3f m, max %.3f m (margin %.2f m)" %
              (least.min(), np.median(least), least.max(), margin))
    if dodged:
        passing = np.array([d["least"] for d in dodged])
        print("clearance going round one: min %.3f m, median %.3f m (margin %.2f m); %d dodges and %d new ways spliced, %d "
              "not passed (%d of the stops in a lane)" % (passing.min(), np.median(passing), margin, o["dodges"], o["reconnects"],
                                                          o["not_passed"], sum(1 for s in stopped if s["lane"])))
    m = run.metrics
    print("lanes completed: %d of %d; finished: %s; %.0f s (%d steps held)" %
          (m["lanes_completed"], m["lanes_total"], run.finished, m["time_s"], o["held_steps"]))

    fig, ax = plt.subplots(figsize=(12, 12))
    s = plan.to_numpy()
    ax.plot(s["x_m"], s["y_m"], color="0.75", lw=0.8, label="plan")
    ax.plot(run.log["x_m"], run.log["y_m"], color="tab:blue", lw=0.6, label="driven")
    for ob in done:
        kept = ob["least"] >= margin - 0.02
        dodge = not ob["stopped"] and ob["on_path"]
        colour = ("tab:red" if ob["least"] <= 0 else "tab:orange" if not kept else
                  "tab:green" if ob["stopped"] else "tab:purple" if dodge else "0.5")
        ax.add_patch(plt.Circle(ob["centre"], ob["radius"], color=colour, alpha=0.8))
        ax.plot(*ob["centre"], "o", ms=4, color=colour)
    ax.plot([], [], "o", color="tab:green", label="stopped the margin before it")
    ax.plot([], [], "o", color="tab:purple", label="gone round (a dodge or a new way), the margin kept")
    ax.plot([], [], "o", color="0.5", label="beside the path (passed)")
    ax.set_aspect("equal")
    ax.set_xlabel("east (m)")
    ax.set_ylabel("north (m)")
    ax.set_title("%d obstacles appearing ahead: %d stops, %d gone round, %d collisions, %d of %d lanes" %
                 (len(done), len(stopped), len(dodged), o["collision_steps"], m["lanes_completed"], m["lanes_total"]))
    ax.legend(loc="upper right")
    fig.savefig(a.out, dpi=110, bbox_inches="tight")
    print("drawing: %s" % a.out)
    return 0 if o["collision_steps"] == 0 else 1


if __name__ == "__main__":
    try:
        sys.exit(main())
    except rowpilot.Error as e:
        print("obstacle_trials: %s" % e, file=sys.stderr)
        sys.exit(e.exit_code)
