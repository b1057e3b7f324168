"""rowpilot: trajectory planning and tracking for 4WIS/4WID crop-row robots.

The compiled module rowpilot._rowpilot does the work; this layer names it and
adds what reads better in Python (docs/python.md).
"""

import json
import os
import tempfile

import numpy as np

from . import _rowpilot
from ._rowpilot import (  # noqa: F401
    CHOICES,
    BadInput,
    Emulator,
    Error,
    Field,
    Infeasible,
    LinkError,
    PtyEmulator,
    Trajectory,
    Vehicle,
    emulate,
    fk,
    ik,
    paper_eds,
)
from . import protocol  # noqa: F401

# Each exception's exit code, as the CLI's (docs/cli.md): sys.exit(e.exit_code).
Error.exit_code = 1
BadInput.exit_code = 2
Infeasible.exit_code = 3
LinkError.exit_code = 4

__all__ = [
    "BadInput", "BenchResult", "Emulator", "Error", "Feature", "FeatureCollection", "Field", "Infeasible", "LinkError",
    "PlanReport", "PtyEmulator", "TrackResult", "Trajectory", "Vehicle", "bench", "controllers", "emulate", "fk", "ik", "paper_eds", "plan",
    "protocol", "smooth", "track", "tracker_gains", "BENCH_DTYPE", "TRAJECTORY_DTYPE",
]

# The trajectory's columns (docs/formats.md, "Trajectory") as a numpy dtype.
TRAJECTORY_DTYPE = np.dtype(
    [
        ("t_s", "f8"),
        ("s_m", "f8"),
        ("x_m", "f8"),
        ("y_m", "f8"),
        ("heading_rad", "f8"),
        ("curvature_1pm", "f8"),
        ("crab_rad", "f8"),
        ("speed_mps", "f8"),
        ("yaw_rate_radps", "f8"),
        ("direction", "U7"),
        ("mode", "U13"),
        ("kind", "U10"),
        ("lane", "i4"),
    ]
)


# --- Features: rows, lanes, headland, ... as GeoJSON for shapely and GeoPandas.


class Feature:
    """One GeoJSON feature of a field: `.kind`, `.id`, `.properties`,
    `.geometry` (a GeoJSON geometry dict), `.coordinates` (numpy, n x 2 for a
    line) and `__geo_interface__` (shapely.geometry.shape takes it)."""

    def __init__(self, feature):
        self._feature = feature
        self.properties = feature["properties"]
        self.geometry = feature["geometry"]
        self.kind = self.properties["kind"]
        self.id = self.properties["id"]

    @property
    def __geo_interface__(self):
        return self._feature

    @property
    def coordinates(self):
        c = self.geometry["coordinates"]
        if self.geometry["type"] == "LineString":
            return np.asarray(c, dtype=float).reshape(-1, 2)
        if self.geometry["type"] == "Polygon":
            return [np.asarray(ring, dtype=float).reshape(-1, 2) for ring in c]
        return [[np.asarray(ring, dtype=float).reshape(-1, 2) for ring in polygon] for polygon in c]

    def __getitem__(self, key):
        return self.properties[key]

    def __repr__(self):
        return "<rowpilot.Feature %s '%s' (%s)>" % (self.kind, self.id, self.geometry["type"])


class FeatureCollection(list):
    """A list of Features that is a GeoJSON FeatureCollection too
    (geopandas.GeoDataFrame.from_features takes it); `by_id` finds one."""

    @property
    def __geo_interface__(self):
        return {"type": "FeatureCollection", "features": [f.__geo_interface__ for f in self]}

    def by_id(self, feature_id):
        for f in self:
            if f.id == feature_id:
                return f
        raise KeyError(feature_id)


def _collection(features):
    return FeatureCollection(Feature(f) for f in features)


_load_field = Field.load
_for_vehicle = Field.for_vehicle


def _paper_prototype():
    """The paper's 4WIS/4WID prototype (examples/vehicles/paper_prototype.yaml, shipped with the package)."""
    return Vehicle.load(os.path.join(os.path.dirname(os.path.abspath(__file__)), "paper_prototype.yaml"))


Vehicle.paper_prototype = staticmethod(_paper_prototype)


def _field_load(path, vehicle=None, lanes="auto", grid_resolution_m=0.1, role_attribute="role", role_map=None):
    """Loads a field file in any format the CLI reads (GeoJSON, WKT, KML,
    fiboa, ISO 11783 TASKDATA.XML, AGRIDS, ...) and derives its lanes and
    headland for `vehicle` (default: the paper's prototype). lanes: auto,
    between or straddle; role_attribute and role_map as the CLI's
    --role-attribute and --role-map (a dict)."""
    if vehicle is None:
        vehicle = _paper_prototype()
    f = _load_field(os.fspath(path), vehicle, lanes, grid_resolution_m, role_attribute, role_map or {})
    f._vehicle = vehicle
    return f


def _field_for_vehicle(self, vehicle):
    """The same field with its lanes and headland derived for another vehicle."""
    f = _for_vehicle(self, vehicle)
    f._vehicle = vehicle
    return f


Field.load = staticmethod(_field_load)
Field.for_vehicle = _field_for_vehicle
Field.rows = property(lambda self: _collection(self._rows("local")), doc="The crop rows (LineStrings, local metres)")
Field.lanes = property(lambda self: _collection(self._lanes("local")), doc="The lanes the robot drives (LineStrings, local metres)")
Field.headland = property(lambda self: Feature(self._headland("local")), doc="The headland (a MultiPolygon, local metres)")
Field.obstacles = property(lambda self: _collection(self._obstacles("local")), doc="Obstacles and no-go zones (Polygons, local metres)")
Field.boundary = property(lambda self: Feature(self._boundary("local")), doc="The field boundary (a Polygon, local metres)")


def _field_wgs84(self):
    """Every feature as GeoJSON in WGS84 (longitude, latitude): a
    FeatureCollection; BadInput for a field that came in local metres."""
    return _collection(self.features("wgs84")["features"])


Field.wgs84 = _field_wgs84


# --- Plans.


class PlanReport:
    """What `rowpilot plan` prints, as values: `transitions` (each with its
    from, to, family, modes, time_s, length_m, stops, reason and every
    candidate), `route`, `lanes_planned`, `lanes_total`, `skipped`, `notes`,
    `reversing`, `lane_transitions` and `transits` (against their kinematic
    lower bounds), `path` (curvature, clearance, stops, steering rates),
    `smoothing` (before and after, when smoothed), and the CLI's texts
    `summary` and `explanation` (str() is the summary)."""

    def __init__(self, report):
        self.__dict__.update(report)

    @property
    def stops(self):
        """Where the robot stands still inside the trajectory (docs/smoother.md)."""
        return self.path["stops"]

    def __str__(self):
        return self.summary

    def __repr__(self):
        return "<rowpilot.PlanReport: %d of %d lanes, %d transitions, %.1f s, %d stops>" % (
            self.lanes_planned, self.lanes_total, len(self.transitions), self.duration_s, self.stops)


def plan(field, vehicle=None, **options):
    """Plans every lane of `field` as `rowpilot plan` does, smoothed unless
    smooth=False, and returns the Trajectory with its PlanReport as `.report`.

    `vehicle` defaults to the one the field was loaded for; another derives
    the field's lanes again for it. Options, as the CLI's flags (docs/python.md):
    pattern, headland_mode, reverse, max_reverse_m, seed, lane_speed_mps,
    transition_speed_mps, transit_speed_mps (None: no cap of its own),
    lateral_accel_mps2, spacing_m, start and end
    ((x_m, y_m, yaw_rad)), ompl_budget, ompl_retry_budget, transit_budget,
    time_limit_s, allow_partial, smooth, resume (a progress file of a
    stream that stopped: only the lanes it has not done, from its last pose
    to the first plan's end, as `rowpilot plan --resume`), and progress
    (called with lanes done and lanes in all; an exception it raises ends
    the plan).
    Raises BadInput for a bad option, Infeasible when a lane cannot be reached."""
    if vehicle is not None and vehicle is not getattr(field, "_vehicle", None):
        field = field.for_vehicle(vehicle)
    trajectory, report = _rowpilot._plan(field, **options)
    trajectory.report = PlanReport(report)
    return trajectory


def smooth(field, trajectory, **options):
    """Smooths a trajectory planned on `field` (plan(..., smooth=False), or any
    trajectory) with Ceres and times it again, as `rowpilot smooth` does.
    Options: lane_speed_mps, transition_speed_mps, transit_speed_mps,
    lateral_accel_mps2. The
    result's `.report` is the smoothing report: `before` and `after` (path
    figures), the runs smoothed and refused, and `text` as the CLI prints it."""
    smoothed, report = _rowpilot._smooth(field, trajectory, **options)
    smoothed.report = report
    return smoothed


def _to_numpy(self):
    """The samples as a structured array with the documented column names (TRAJECTORY_DTYPE)."""
    c = self._columns()
    a = np.empty(len(self), dtype=TRAJECTORY_DTYPE)
    for i, name in enumerate(TRAJECTORY_DTYPE.names[:9]):
        a[name] = c["values"][:, i]
    for k, (name, table) in enumerate(zip(("direction", "mode", "kind"), c["tables"])):
        a[name] = np.asarray(table, dtype=TRAJECTORY_DTYPE[name])[c["codes"][:, k]]
    a["lane"] = c["lane"]
    return a


def _umask():
    """The process's umask, read without changing it (Linux), else by setting it back at once."""
    try:
        with open("/proc/self/status") as status:
            for line in status:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except OSError:
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _write_atomically(path, text):
    """Writes `text` (UTF-8) to `path` as the CLI writes its outputs: a
    temporary file in the same folder (mode 0666 less the umask, as open()
    would make it), then a rename; BadInput naming `path` when it cannot be
    written."""
    path = os.fsdecode(os.fspath(path))
    folder = os.path.dirname(os.path.abspath(path))
    try:
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=".rowpilot-", suffix=".tmp")
    except OSError as e:
        raise BadInput("%s: cannot write output (%s)" % (path, e.strerror)) from None
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            os.fchmod(f.fileno(), 0o666 & ~_umask())
            f.write(text)
        os.replace(tmp, path)
    except BaseException as e:
        if os.path.exists(tmp):
            os.unlink(tmp)
        if isinstance(e, OSError):
            raise BadInput("%s: cannot write output (%s)" % (path, e.strerror)) from None
        raise


def _save(self, path):
    """Writes the trajectory JSON (or CSV, for a .csv path) atomically."""
    csv = os.fsdecode(os.fspath(path)).lower().endswith(".csv")
    _write_atomically(path, self.to_csv() if csv else self.to_json())


def _from_numpy(samples, vehicle="", origin_wgs84=None, field=None, lane_ids=None):
    """A Trajectory from a structured array with TRAJECTORY_DTYPE's fields
    (a path of your own, to track or stream), checked as a trajectory file
    is: BadInput naming the sample and column otherwise. `vehicle` is the
    profile's name; `origin_wgs84` (lat, lon) the local frame's origin;
    `field` and `lane_ids` what it was planned on (a progress file is
    checked against them)."""
    samples = np.asarray(samples)
    missing = [n for n in TRAJECTORY_DTYPE.names if samples.dtype.names is None or n not in samples.dtype.names]
    if missing:
        raise BadInput("from_numpy: the array has no column " + ", ".join(missing) + " (TRAJECTORY_DTYPE)")
    columns = [samples[n].tolist() for n in TRAJECTORY_DTYPE.names]
    doc = {"format": "rowpilot-trajectory", "version": 1, "vehicle": vehicle, "columns": list(TRAJECTORY_DTYPE.names),
           "samples": [list(row) for row in zip(*columns)]}
    if origin_wgs84 is not None:
        doc["origin_wgs84"] = [float(origin_wgs84[0]), float(origin_wgs84[1])]
    if field is not None:
        doc["field"] = str(field)
    if lane_ids is not None:
        doc["lanes"] = [str(i) for i in lane_ids]
    return Trajectory.from_json(json.dumps(doc), "<numpy array>")


Trajectory.to_numpy = _to_numpy
Trajectory.from_numpy = staticmethod(_from_numpy)
Trajectory.save = _save
Trajectory.report = None


# --- Path following.


def _log_array(log):
    names = log["columns"]
    dtype = [(n, "U7") if n == "phase" else (n, "i8") if n == "segment" else (n, "f8") for n in names]
    a = np.empty(len(log["phase"]), dtype=dtype)
    numeric = [n for n in names if n != "phase"]
    for i, n in enumerate(numeric):
        a[n] = log["values"][:, i]
    a["phase"] = log["phase"]
    return a


class TrackResult:
    """One closed-loop run: `metrics` (a dict, the keys of `rowpilot bench
    --out`'s metrics), `log` (a structured array with the columns of the
    tracking log, docs/formats.md), `finished`, and `obstacles` (a dict:
    reported, refused, holds, too_close, resumed, dodges, not_passed, reconnects, held_steps,
    collision_steps, min_clearance_m (None when no obstacle stood) and
    events, a list of (t_s, text); docs/tracker.md, "Obstacles while
    driving")."""

    def __init__(self, result):
        self.metrics = result["metrics"]
        self.log = _log_array(result["log"])
        self.finished = self.metrics["finished"]
        self.obstacles = result["obstacles"]

    def __repr__(self):
        m = self.metrics
        return "<rowpilot.TrackResult: cross-track rms %.2f cm, max %.2f cm, %.1f s%s>" % (
            100 * m["cross_track_rms_m"], 100 * m["cross_track_max_m"], m["time_s"], "" if self.finished else ", NOT finished")


def track(trajectory, vehicle, controller="mpc", noise=0.0, heading_noise=0.0, latency=0.0, mu=0.8, side_slope=0.0, grade=0.0,
          pose_error="white", fix_losses_per_hour=None, body="tyres", perfect_actuators=False, seed=1, rate_hz=50.0, gains=None,
          time_limit_factor=3.0, obstacles=None, field=None):
    """Follows `trajectory` with `controller` (controllers() lists them) on
    the closed-loop simulator, as `rowpilot track` does. SI throughout: noise
    (white pose sigma, m), heading_noise (rad), latency (s, the controller is
    told it), mu (ground friction), side_slope and grade (rad), pose_error
    ('white' or 'rtk': the profile's Gauss-Markov RTK model),
    fix_losses_per_hour (rtk only), body ('tyres' or 'kinematic'); gains: a
    dict of the controller's and the tracker's gains by name
    (docs/tracker.md). obstacles: a list of (t_s, text) pairs, each text a
    datagram of the obstacle format (docs/formats.md, "Obstacle input", e.g.
    "disc dog 12.5 3.25 0.4 life=5" or "clear dog"), reported at simulated
    time t_s; or a function f(t_s, x_m, y_m, yaw_rad) called before each
    control step with the true pose, returning such texts (or None). The
    tracker stops before them; with field (the Field the trajectory was
    planned on, load_field), it dodges one in a lane where the lane leaves
    room (docs/planner.md, "Replanning round an obstacle"), and refuses
    obstacles outside the field's boundary. Returns a TrackResult; a run
    that does not finish is not an error (see .finished)."""
    r = _rowpilot._track(trajectory, vehicle, controller, seed, rate_hz, gains, time_limit_factor, obstacles, field, noise=noise,
                         heading_noise=heading_noise, latency=latency, mu=mu, side_slope=side_slope, grade=grade,
                         pose_error=pose_error, fix_losses_per_hour=fix_losses_per_hour, body=body,
                         perfect_actuators=perfect_actuators)
    return TrackResult(r)


def controllers():
    """The controller table: a list of dicts (name, label, summary,
    steers_rear, gains: name, default, min, max, help), as `rowpilot
    controllers --format json` gives it. The tracker's own gains, which every
    controller takes, are tracker_gains()."""
    return _rowpilot._controllers()["controllers"]


def tracker_gains():
    """The gains every controller takes (the tracker's own), as controllers() gives each controller's."""
    return _rowpilot._controllers()["tracker_gains"]


BENCH_DTYPE = np.dtype(
    [("condition", "U32"), ("scenario", "U32"), ("controller", "U20"), ("seed_index", "i4"), ("cross_track_rms_m", "f8"),
     ("cross_track_p95_m", "f8"), ("cross_track_max_m", "f8"), ("heading_rms_deg", "f8"), ("wheel_speed_error_pct", "f8", (4,)),
     ("scrub_rms_mps", "f8"), ("time_s", "f8"), ("distance_m", "f8"), ("lanes_completed", "i4"), ("lanes_total", "i4"),
     ("limited_steps", "i4"), ("non_rigid_steps", "i4"), ("stopped_steps", "i4"), ("peak_steer_rate_deg_s", "f8"),
     ("peak_steer_accel_deg_s2", "f8"), ("peak_wheel_accel_mps2", "f8"), ("steer_travel_deg", "f8"), ("finished", "?")]
)


class BenchResult:
    """A suite's cells: `cells` (dicts of condition, scenario, controller,
    not_driveable (None or why), and for a driven cell the statistics over
    the seeds of cross_track_rms_m / _p95_m / _max_m (median, ci95, p95,
    max), finished, peak_steer_rate_deg_s, peak_steer_accel_deg_s2, runs
    (each seed's metrics) and, with logs=True, log (the first seed's)),
    `conditions`, `seeds`, `noise_floor` (with noise_floor=True) and
    to_numpy() (one row per run, BENCH_DTYPE). For suite='paper', `rows`:
    the paper's Table 2 samples with both mappings, as `rowpilot bench
    --suite paper`."""

    def __init__(self, result):
        self.suite = result["suite"]
        self.conditions = result.get("conditions")
        self.seeds = result.get("seeds")
        self.cells = result.get("cells", [])
        self.noise_floor = result.get("noise_floor")
        self.rows = result.get("rows", [])
        for c in self.cells:
            if "log" in c:
                c["log"] = _log_array(c["log"])

    def cell(self, scenario, controller, condition=None):
        """The cell of a scenario and controller (in `condition`, by default the first)."""
        condition = condition if condition is not None else self.conditions[0]["name"]
        for c in self.cells:
            if (c["condition"], c["scenario"], c["controller"]) == (condition, scenario, controller):
                return c
        raise KeyError((condition, scenario, controller))

    def to_numpy(self):
        runs = [(c, k, m) for c in self.cells if c["not_driveable"] is None for k, m in enumerate(c["runs"])]
        a = np.zeros(len(runs), dtype=BENCH_DTYPE)
        for i, (c, k, m) in enumerate(runs):
            a[i]["condition"], a[i]["scenario"], a[i]["controller"], a[i]["seed_index"] = c["condition"], c["scenario"], c["controller"], k
            for name in BENCH_DTYPE.names[4:]:
                a[i][name] = m[name]
        return a


def bench(vehicle, suite="default", controllers=None, gains=None, seed=1, seeds=20, conditions="base", speed=None, plans=None,
          rate_hz=50.0, jobs=1, progress=None, logs=False, noise_floor=False, **condition):
    """Runs the path-following benchmark as `rowpilot bench` does: every
    scenario (and each (name, Trajectory) of `plans`) followed by every
    controller (or those named in `controllers`) that can drive it, over
    `seeds` seeds, under each condition of the set `conditions` ('base' or
    'sweep', docs/tracker.md). Any of noise, heading_noise, latency, mu,
    side_slope, grade, pose_error, fix_losses_per_hour, body,
    perfect_actuators, or speed (m/s), replaces the base condition (the
    rest as track() defaults them). gains: by name, each taken by the
    controllers that have it. jobs: threads (results do not depend on it).
    progress(done, total) after runs. noise_floor=True also measures how
    much of the pose error reaches the path. suite='paper': the paper's
    bench experiment. Returns a BenchResult."""
    if suite == "paper":
        given = (("controllers", controllers), ("gains", gains), ("progress", progress), ("speed", speed), ("plans", plans))
        extra = [name for name, value in given if value is not None]
        extra += (["rate_hz"] if rate_hz != 50.0 else []) + (["logs"] if logs else []) + (["noise_floor"] if noise_floor else [])
        extra += (["seeds"] if seeds != 20 else []) + (["conditions"] if conditions != "base" else []) + (["jobs"] if jobs != 1 else [])
        extra += sorted(condition)
        if extra:
            raise BadInput("bench: suite='paper' takes only the vehicle and seed, not " + ", ".join(extra))
        return BenchResult(_rowpilot._bench_paper(vehicle, seed))
    if suite != "default":
        raise BadInput("suite: '%s' is not default or paper" % suite)
    return BenchResult(_rowpilot._bench_default(vehicle, controllers, seed, rate_hz, gains, progress, logs, seeds, conditions, speed, plans,
                                                jobs, noise_floor, **condition))
