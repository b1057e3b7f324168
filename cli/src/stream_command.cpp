// rowpilot stream: send a plan's or a bench profile's setpoints to the firmware.

#include <unistd.h>

#include <atomic>
#include <cmath>
#include <csignal>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "atomic_write.hpp"
#include "commands.hpp"
#include "field_plot.hpp"
#include "output.hpp"
#include "rowpilot/core/angles.hpp"
#include "rowpilot/core/error.hpp"
#include "rowpilot/core/format.hpp"
#include "rowpilot/inputs/obstacle_input.hpp"
#include "rowpilot/inputs/pose_auth.hpp"
#include "rowpilot/link/stream_log.hpp"
#include "rowpilot/link/streamer.hpp"
#include "rowpilot/link/wire_units.hpp"
#include "rowpilot/maps/field_io.hpp"
#include "rowpilot/pipeline/field_plan.hpp"
#include "rowpilot/pipeline/live_tracking.hpp"
#include "rowpilot/pipeline/progress.hpp"
#include "rowpilot/pipeline/stream_schedule.hpp"
#include "rowpilot/planner/trajectory_io.hpp"
#include "rowpilot/vehicle_model/kinematics.hpp"
#include "rowpilot/vehicle_model/paper_eds.hpp"
#include "rowpilot/vehicle_model/paper_profiles.hpp"
#include "rowpilot/vehicle_model/profile_yaml.hpp"
#include "track_options.hpp"

namespace rowpilot::cli {

using inputs::NmeaPoseDecoder;
using inputs::PoseDecoder;
using inputs::TextPoseDecoder;
using inputs::UdpPoseInput;
using pipeline::LiveTrackingSummary;
using pipeline::TrackingSource;
using pipeline::wire_schedule;
namespace {

std::atomic<bool> g_stop{false};
extern "C" void on_stop_signal(int) { g_stop = true; }

struct StreamCliOptions {
  std::string port;
  int baud = 115200;
  std::string plan_path;
  std::string profile_name;
  std::string vehicle_path;
  std::string model = "exact";
  double speed_mps = kPaperBenchSpeedMps;
  double rate_hz = 50.0;
  int valid_ms = 100;
  int watchdog_ms = 200;
  int boot_timeout_ms = 5000;
  int reconnect_timeout_ms = 5000;
  int homing_timeout_ms = 30000;
  double duration_s = 0.0;
  std::string log_path;
  bool quiet = false;
  bool closed_loop = false;
  std::string svg_path;
  std::string pose_udp;
  bool pose_bind_nonlocal = false;
  std::string pose_format = "text";
  std::string pose_key_path;
  int pose_auth_window_ms = 1000;
  std::string obstacle_udp;
  bool obstacle_bind_nonlocal = false;
  std::string obstacle_key_path;  // default: pose_key_path
  std::string field_path;
  bool no_dodge = false;
  std::string progress_path;  // default with --resume: the resumed file
  std::string resume_path;
  double pose_timeout_s = inputs::PoseGateOptions{}.max_silence_s;
  std::string controller = "mpc";
  std::vector<std::string> gains;
};

// Progress on stderr: one updating line on a terminal, a line every 5 s otherwise.
class Progress final : public link::StreamObserver {
 public:
  explicit Progress(bool quiet) : quiet_(quiet), tty_(::isatty(STDERR_FILENO) != 0) {}
  void on_progress(const link::StreamStats& s, double duration_s) override {
    if (quiet_) return;
    if (!tty_ && s.stream_time_s < next_line_s_) return;
    next_line_s_ = s.stream_time_s + 5.0;
    std::string line = "stream " + fixed(s.stream_time_s, 1) + (duration_s > 0 ? " / " + fixed(duration_s, 1) : "") + " s  sent " +
                       std::to_string(s.setpoints_sent) + "  telemetry " + std::to_string(s.telemetry_received) + "  faults 0x" +
                       hex4(s.firmware_faults);
    if (tty_) {
      std::cerr << "\r" << line << "   " << std::flush;
      dirty_ = true;
    } else {
      std::cerr << line << "\n";
    }
  }
  void on_event(double host_time_s, std::string_view text) override {
    if (quiet_) return;
    end_line();
    std::cerr << "[" << fixed(host_time_s, 2) << " s] " << text << "\n";
  }
  void end_line() {
    if (dirty_) std::cerr << "\n";
    dirty_ = false;
  }
  static std::string hex4(unsigned v) {
    static constexpr char kHex[] = "0123456789abcdef";
    std::string s(4, '0');
    for (int i = 3; i >= 0; --i, v >>= 4) s[static_cast<std::size_t>(i)] = kHex[v & 0xF];
    return s;
  }

 private:
  bool quiet_;
  bool tty_;
  bool dirty_ = false;
  double next_line_s_ = 0.0;
};

void check_options(const StreamCliOptions& o) {
  if (o.plan_path.empty() == o.profile_name.empty()) throw_bad_input("give exactly one of --plan FILE and --profile NAME");
  if (o.valid_ms < 0 || o.valid_ms > 65535) throw_bad_input("--valid-ms must be in [0, 65535]");
  check_watchdog_ms(o.watchdog_ms);
  if (o.closed_loop && o.plan_path.empty()) throw_bad_input("--closed-loop follows a --plan");
  if (!o.svg_path.empty() && !o.closed_loop) throw_bad_input("--svg draws the odometry of a --closed-loop run");
  if (!o.pose_udp.empty() && !o.closed_loop) throw_bad_input("--pose-udp feeds the tracker of a --closed-loop run");
  if (o.pose_bind_nonlocal && o.pose_udp.empty()) throw_bad_input("--pose-bind-nonlocal goes with --pose-udp HOST:PORT");
  if (!o.pose_key_path.empty() && o.pose_udp.empty()) throw_bad_input("--pose-key authenticates the datagrams of --pose-udp");
  if (o.pose_auth_window_ms < 10 || o.pose_auth_window_ms > 60000) throw_bad_input("--pose-auth-window-ms must be in [10, 60000]");
  if (!o.obstacle_udp.empty() && !o.closed_loop) throw_bad_input("--obstacle-udp feeds the tracker of a --closed-loop run");
  if (o.obstacle_bind_nonlocal && o.obstacle_udp.empty()) throw_bad_input("--obstacle-bind-nonlocal goes with --obstacle-udp HOST:PORT");
  if (!o.obstacle_key_path.empty() && o.obstacle_udp.empty())
    throw_bad_input("--obstacle-key authenticates the datagrams of --obstacle-udp");
  if (o.no_dodge && (o.obstacle_udp.empty() || o.field_path.empty())) throw_bad_input("--no-dodge goes with --obstacle-udp and --field");
  if (!o.field_path.empty() && o.obstacle_udp.empty() && o.resume_path.empty())
    throw_bad_input("--field bounds the obstacles of --obstacle-udp, or is what --resume plans the rest of");
  if (!o.progress_path.empty() && !o.closed_loop) throw_bad_input("--progress records a --closed-loop run");
  if (!o.resume_path.empty() && !o.closed_loop) throw_bad_input("--resume follows the rest of a field --closed-loop");
  if (!o.resume_path.empty() && o.field_path.empty()) throw_bad_input("--resume plans the rest of the field: give it with --field FILE");
  if (!(o.pose_timeout_s >= 0.0 && o.pose_timeout_s <= 3600.0)) throw_bad_input("--pose-timeout must be in [0, 3600] s (0: none)");
  if (o.duration_s < 0.0 || !std::isfinite(o.duration_s)) throw_bad_input("--duration must be a positive number of seconds");
}

// What is streamed: a replayed schedule, or a tracker closing the loop.
struct StreamJob {
  std::vector<link::TimedSetpoint> schedule;               // open loop (the closed loop checks the plan with it too)
  std::optional<planner::Trajectory> plan;                 // the plan followed, closed loop
  std::unique_ptr<UdpPoseInput> poses;                     // external poses, closed loop
  const inputs::AuthenticatedPoseDecoder* auth = nullptr;  // their authentication, owned by `poses`
  std::unique_ptr<inputs::UdpObstacleInput> obstacles;     // obstacle reports, closed loop
  std::unique_ptr<TrackingSource> tracking;                // closed loop
  std::string what;
};

StreamJob bench_profile_job(const StreamCliOptions& o, const VehicleProfile& vehicle) {
  const auto c = parse_paper_case(o.profile_name);
  if (!c) throw_bad_input("--profile: '" + o.profile_name + "' is not one of paper-case1, paper-case2, paper-case3");
  if (o.model != "exact" && o.model != "paper") throw_bad_input("--model must be exact or paper");
  const auto mapping = o.model == "paper" ? tracker::EdsMapping::paper : tracker::EdsMapping::exact;
  StreamJob job;
  job.schedule =
      wire_schedule(tracker::paper_profile_setpoints(*c, mapping, o.speed_mps, o.rate_hz, vehicle), vehicle, std::string(to_string(*c)));
  job.what = std::string(to_string(*c)) + " (" + o.model + " EDS, " + fixed(o.speed_mps, 3) + " m/s)";
  return job;
}

// A UDP input channel of a closed-loop run: its endpoint, and its key when
// authenticated. Unauthenticated input steers the robot: off this machine it
// must be asked for (`nonlocal`), and is warned about.
struct Channel {
  inputs::UdpEndpoint at;
  std::optional<inputs::InputKey> key;
  inputs::AuthOptions auth;
};

Channel open_channel(const StreamCliOptions& o, std::string_view flag, const std::string& address, const std::string& key_path,
                     bool nonlocal, std::string_view what) {
  Channel c;
  try {
    c.at = inputs::parse_udp_endpoint(address);
  } catch (const Error& e) {
    throw Error(e.kind(), std::string(flag) + ": " + e.what());
  }
  c.auth.window_us = static_cast<std::uint64_t>(o.pose_auth_window_ms) * 1000u;
  if (!key_path.empty()) {
    c.key = inputs::load_input_key(key_path);
  } else if (!c.at.loopback()) {
    const std::string key_flag = std::string(flag.substr(0, flag.find("-udp"))) + "-key";
    if (!nonlocal) {
      throw_bad_input(std::string(flag) + ": " + c.at.host +
                      " is not a loopback address: any machine that can reach it could steer the robot with unauthenticated " +
                      std::string(what) + "; authenticate them with " + key_flag + " FILE, or give " +
                      key_flag.substr(0, key_flag.size() - 4) + "-bind-nonlocal to bind it anyway");
    }
    std::cerr << "rowpilot: warning: " << what << " from UDP " << c.at.host << ":" << c.at.port
              << " are not authenticated: anything that can send to it steers the robot\n";
  }
  return c;
}

// The UDP pose input of a closed-loop run, authenticated with --pose-key.
void open_pose_input(const StreamCliOptions& o, const planner::Trajectory& plan, StreamJob& job) {
  const auto format = std::optional<inputs::PoseFormat>(value_named(inputs::kPoseFormats, o.pose_format, "--pose-format"));
  std::optional<maps::GeoOrigin> origin;
  if (plan.origin_lat_deg && plan.origin_lon_deg) origin = maps::GeoOrigin{*plan.origin_lat_deg, *plan.origin_lon_deg, 0.0};
  if (*format == inputs::PoseFormat::nmea && !origin) {
    throw_bad_input(o.plan_path + ": --pose-format nmea needs the plan's WGS84 origin (plan a field given in WGS84)");
  }
  Channel c = open_channel(o, "--pose-udp", o.pose_udp, o.pose_key_path, o.pose_bind_nonlocal, "poses");
  std::unique_ptr<PoseDecoder> decoder = inputs::make_pose_decoder(*format, origin);
  if (c.key) {
    auto checked = std::make_unique<inputs::AuthenticatedPoseDecoder>(std::move(*c.key), std::move(decoder), c.auth);
    job.auth = checked.get();
    decoder = std::move(checked);
  }
  job.poses = std::make_unique<UdpPoseInput>(c.at.host, c.at.port, std::move(decoder));
  job.what += ", " + std::string(job.auth ? "authenticated " : "") + o.pose_format + " poses from UDP " + c.at.host + ":" +
              std::to_string(c.at.port);
}

// The UDP obstacle input, authenticated with --obstacle-key (or --pose-key's file), bounded by --field; on
// --field (unless --no-dodge), obstacles in a lane are dodged where the lane leaves room.
void open_obstacle_input(const StreamCliOptions& o, const VehicleProfile& vehicle, const planner::Trajectory& plan, StreamJob& job) {
  const std::string& key_path = o.obstacle_key_path.empty() ? o.pose_key_path : o.obstacle_key_path;
  Channel c = open_channel(o, "--obstacle-udp", o.obstacle_udp, key_path, o.obstacle_bind_nonlocal, "obstacles");
  const bool sealed = c.key.has_value();
  inputs::ObstacleDecoder decoder = sealed ? inputs::ObstacleDecoder(std::move(*c.key), c.auth) : inputs::ObstacleDecoder();
  job.obstacles = std::make_unique<inputs::UdpObstacleInput>(c.at.host, c.at.port, std::move(decoder));
  std::optional<maps::Polygon> area;
  if (!o.field_path.empty()) {
    const pipeline::PreparedField field = pipeline::prepare_field(o.field_path, vehicle);
    area = field.field.boundary;
    if (!o.no_dodge) {
      job.tracking->dodge_with(pipeline::replanner_for(field, plan, "--field " + o.field_path));
      job.what += ", dodging in lanes";
    }
  }
  job.tracking->watch_obstacles(job.obstacles.get(), std::move(area));
  job.what += ", " + std::string(sealed ? "authenticated " : "") + "obstacles from UDP " + c.at.host + ":" + std::to_string(c.at.port);
}

// With --resume: the rest of the field the progress file has not done,
// planned on --field from the robot's last pose; the progress to go on with.
planner::Trajectory rest_of_plan(const StreamCliOptions& o, const VehicleProfile& vehicle, const planner::Trajectory& first,
                                 pipeline::FieldProgress& progress) {
  progress = pipeline::load_progress(o.resume_path);
  pipeline::check_progress_belongs(progress, first.vehicle, first.field, first.lanes, o.resume_path);
  const pipeline::PreparedField field = pipeline::prepare_field(o.field_path, vehicle);
  const pipeline::PlanJob job = pipeline::rest_of_field(field, progress, pipeline::PlanJob{}, o.resume_path);
  if (!o.quiet) {
    std::cerr << "resuming " << o.resume_path << ": " << progress.done.size() << " of " << progress.lanes.size()
              << " lanes done; planning the other " << job.plan.lanes->size() << " from the robot's last pose\n";
  }
  return pipeline::plan_field(field, job).plan.trajectory;
}

StreamJob plan_job(const StreamCliOptions& o, const VehicleProfile& vehicle) {
  StreamJob job;
  std::optional<pipeline::FieldProgress> resumed;
  planner::Trajectory plan = planner::load_trajectory(o.plan_path);
  if (!o.resume_path.empty()) plan = rest_of_plan(o, vehicle, plan, resumed.emplace());
  // Every sample must be realisable before anything moves, closed loop or not.
  job.schedule = wire_schedule(tracker::trajectory_setpoints(plan, vehicle, o.plan_path), vehicle, o.plan_path);
  job.what = o.plan_path + " (" + std::to_string(plan.samples.size()) + " samples, " + fixed(plan.duration_s(), 1) + " s)";
  if (!o.closed_loop) return job;
  const tracker::TrackerConfig config{o.controller, parse_gains(o.gains), 0.0, 1};
  if (const auto why = tracker::why_not_driveable(tracker::controller_named(o.controller, "--controller"), plan, vehicle)) {
    throw_bad_input(o.plan_path + ": " + *why);
  }
  job.plan = plan;
  if (!o.pose_udp.empty()) {
    open_pose_input(o, plan, job);
    inputs::PoseGateOptions gate;
    gate.max_silence_s = o.pose_timeout_s;
    job.tracking = std::make_unique<TrackingSource>(plan, vehicle, config, o.rate_hz, *job.poses, gate);
  } else {
    job.tracking = std::make_unique<TrackingSource>(plan, vehicle, config, o.rate_hz);
  }
  if (!o.obstacle_udp.empty()) open_obstacle_input(o, vehicle, plan, job);
  if (!o.progress_path.empty() || resumed) {
    const std::string path = o.progress_path.empty() ? o.resume_path : o.progress_path;
    job.tracking->keep_progress(path, resumed ? *resumed : pipeline::progress_of(plan, o.plan_path));
    job.what += ", progress in " + path;
  }
  job.what += ", closed loop on wheel odometry (" + o.controller + ")";
  return job;
}

link::StreamOptions stream_options(const StreamCliOptions& o, const VehicleProfile& vehicle) {
  link::StreamOptions so;
  so.baud = o.baud;
  so.rate_hz = o.rate_hz;
  so.valid_ms = static_cast<std::uint16_t>(o.valid_ms);
  so.boot_timeout_ms = o.boot_timeout_ms;
  so.reconnect_timeout_ms = o.reconnect_timeout_ms;
  so.homing_timeout_ms = o.homing_timeout_ms;
  so.config = link::to_wire_config(vehicle, static_cast<std::uint16_t>(o.watchdog_ms));
  return so;
}

// Streams with Ctrl-C and SIGTERM asking for a stop; the log so far is kept whatever happens.
link::StreamResult stream_with_signals(const StreamCliOptions& o, link::SetpointSource& source, const link::StreamOptions& so,
                                       link::StreamObserver& observer, std::optional<AtomicFileWriter>& log_file) {
  g_stop = false;
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);
  link::StreamResult r;
  try {
    r = link::stream_setpoints(o.port, source, so, observer, g_stop);
  } catch (...) {
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
    if (log_file) log_file->commit();
    throw;
  }
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  if (log_file) log_file->commit();
  return r;
}

// `ended`: how the stream ended when the source ended it early, not at the end of the plan.
void print_link_report(const link::StreamResult& r, std::string_view ended) {
  const link::StreamStats& s = r.stats;
  std::cout << "stream: " << (ended.empty() ? to_string(r.end) : ended) << " after " << fixed(s.stream_time_s, 2) << " s"
            << (r.stop_sent ? ", STOP sent" : ", STOP could not be sent") << "\n"
            << "  sent " << s.frames_sent << " frames (" << s.setpoints_sent << " SETPOINT), received " << s.frames_received << " ("
            << s.telemetry_received << " TELEMETRY, " << s.heartbeats_received << " HEARTBEAT)\n";
  if (s.firmware_last_seq) {
    const bool all = *s.firmware_last_seq == s.last_seq_sent && s.firmware_errors == 0;
    std::cout << "  firmware received up to seq " << *s.firmware_last_seq << " of " << s.last_seq_sent << " sent, " << s.firmware_errors
              << " rejected" << (all ? ": nothing lost" : "") << "\n";
  }
  if (s.firmware_stale_setpoints) {
    std::cout << "  firmware dropped " << s.firmware_stale_setpoints << " SETPOINT(s) as older than one it had applied\n";
  }
  std::cout << "  firmware faults at the end: " << link::describe_faults(s.firmware_faults) << "\n";
  if (s.decode_errors || s.received_seq_gaps) {
    std::cout << "  from the firmware: " << s.decode_errors << " corrupt, " << s.received_seq_gaps << " missing frames\n";
  }
  if (s.config_round_trip_ms) std::cout << "  CONFIG round trip " << fixed(*s.config_round_trip_ms, 2) << " ms\n";
  if (s.reconnects) std::cout << "  reconnected " << s.reconnects << " time(s)\n";
  if (s.late_ticks) std::cout << "  " << s.late_ticks << " send periods missed (host too slow)\n";
}

void print_tracking_report(const StreamCliOptions& o, const StreamJob& job) {
  const LiveTrackingSummary t = job.tracking->summary();
  std::cout << "  closed loop: " << t.segments_done << " of " << t.segments_total << " segments, " << fixed(t.distance_m, 1)
            << " m on odometry, cross-track RMS " << fixed(100.0 * t.cross_track_rms_m, 1) << " cm (max "
            << fixed(100.0 * t.cross_track_max_m, 1) << "), " << fixed(100.0 * t.end_error_m, 1) << " cm from the plan's end, "
            << t.telemetry << " TELEMETRY used\n";
  if (job.poses) {
    std::cout << "  external poses: " << t.fixes << " used of " << job.poses->received() << " received (" << job.poses->rejected()
              << " rejected), longest gap " << fixed(t.max_fix_gap_s, 2) << " s\n";
    if (job.auth) {
      std::cout << "  authentication: " << job.auth->forged() << " forged, " << job.auth->replayed() << " replayed, " << job.auth->stale()
                << " outside the clock window, " << job.auth->malformed() << " without the RPA1 header\n";
    }
    if (t.jumps_rejected) std::cout << "  " << t.jumps_rejected << " pose(s) rejected as jumps (the last " << t.last_jump << ")\n";
  }
  if (const auto& p = job.tracking->progress()) {
    std::cout << "  progress: " << t.lanes_done << " of " << t.lanes_total << " lanes of this plan driven to their end, " << p->done.size()
              << " of " << p->lanes.size() << " of the field" << (p->finished ? ", the plan's end reached" : "") << "\n";
    if (!t.progress_error.empty()) std::cout << "  progress file: the last write failed: " << t.progress_error << "\n";
  }
  if (job.obstacles) {
    const inputs::ObstacleDecoder& d = job.obstacles->decoder();
    std::cout << "  obstacles: " << t.obstacles.reported << " report(s) applied, " << t.obstacles.refused << " refused, of "
              << job.obstacles->received() << " datagram(s) (" << d.rejected() << " rejected"
              << (d.last_error().empty() ? "" : ", the last not reports: " + d.last_error()) << "); " << t.obstacles.holds
              << " stop(s) for one ahead (" << t.obstacles.too_close << " inside the braking distance), " << t.held_steps << " steps held; "
              << t.obstacles.dodges << " dodge(s) round one in a lane, " << t.obstacles.reconnects
              << " new way(s) round one off the lanes, " << t.obstacles.not_passed << " that could not be passed\n";
    if (const auto& a = d.authenticator()) {
      std::cout << "  obstacle authentication: " << a->forged() << " forged, " << a->replayed() << " replayed, " << a->stale()
                << " outside the clock window, " << a->malformed() << " without the RPO1 header\n";
    }
  }
  if (t.stopped > 0) std::cout << "  the tracker stopped the robot in " << t.stopped << " steps: " << t.last_stop_reason << "\n";
  if (!o.svg_path.empty()) {
    draw_driven_paths(o.svg_path, *job.plan, {{"odometry (" + o.controller + ")", job.tracking->path()}},
                      "planned (grey) and driven on wheel odometry");
    std::cout << "  drawing: " << o.svg_path << "\n";
  }
}

int run_stream(const StreamCliOptions& o) {
  check_options(o);
  const VehicleProfile vehicle = load_vehicle_profile(o.vehicle_path);
  const FirmwareUnits units = link::wire_units(vehicle);
  StreamJob job = o.profile_name.empty() ? plan_job(o, vehicle) : bench_profile_job(o, vehicle);
  if (o.duration_s > 0.0) std::erase_if(job.schedule, [&](const link::TimedSetpoint& s) { return s.t_s > o.duration_s; });
  std::optional<link::ReplaySource> replay;
  if (!job.tracking) replay.emplace(std::move(job.schedule));
  link::TimeLimitedSource source(job.tracking ? static_cast<link::SetpointSource&>(*job.tracking) : *replay,
                                 job.tracking ? o.duration_s : 0.0);
  const link::StreamOptions so = stream_options(o, vehicle);

  std::optional<AtomicFileWriter> log_file;
  std::optional<link::CsvStreamLog> log;
  if (!o.log_path.empty()) {
    log_file.emplace(o.log_path);
    log.emplace(log_file->stream(), units);
  }
  link::StreamObserver no_log;
  Progress progress(o.quiet);
  link::TeeObserver log_and_progress(log ? static_cast<link::StreamObserver&>(*log) : no_log, progress);
  link::TeeObserver observer(log_and_progress, job.tracking ? static_cast<link::StreamObserver&>(*job.tracking) : no_log);
  if (job.tracking) {
    job.tracking->on_obstacle_event(
        [&](double host_time_s, const tracker::ObstacleEvent& e) { log_and_progress.on_event(host_time_s, e.text); });
  }

  if (!o.quiet) std::cerr << "streaming " << job.what << " to " << o.port << " at " << fixed(o.rate_hz, 0) << " Hz; Ctrl-C stops\n";
  const link::StreamResult r = stream_with_signals(o, source, so, observer, log_file);
  progress.end_line();
  const std::string aborted = job.tracking ? job.tracking->summary().abort_reason : std::string();
  print_link_report(r, aborted.empty() || r.end != link::StreamEnd::end_of_plan ? "" : "stopped by the closed loop");
  if (job.tracking) print_tracking_report(o, job);
  if (!o.log_path.empty()) std::cout << "  log: " << o.log_path << "\n";
  if (!aborted.empty() && r.end == link::StreamEnd::end_of_plan) {
    throw Error(ErrorKind::link, "closed loop stopped before the plan's end: " + aborted);
  }

  switch (r.end) {
    case link::StreamEnd::end_of_plan:
      return 0;
    case link::StreamEnd::user_stop:
      return 130;
    case link::StreamEnd::link_lost:
    case link::StreamEnd::no_heartbeat:
    case link::StreamEnd::config_refused:
    case link::StreamEnd::homing_timeout:
    case link::StreamEnd::estop:
      throw Error(ErrorKind::link, r.message);
  }
  return 1;
}

}  // namespace

Run add_stream_command(CLI::App& app) {
  auto o = std::make_shared<StreamCliOptions>();
  CLI::App* cmd = app.add_subcommand("stream", "Stream setpoints to the firmware over serial (docs/protocol.md)");
  cmd->add_option("--port", o->port, "Serial device of the Mega (or the emulator's pty)")->required();
  cmd->add_option("--baud", o->baud, "Baud rate, 8N1")->capture_default_str();
  auto* plan =
      cmd->add_option("--plan", o->plan_path, "Trajectory JSON to replay open-loop or follow with --closed-loop (docs/formats.md)");
  auto* profile = cmd->add_option("--profile", o->profile_name, "A bench profile of the paper: paper-case1, paper-case2, paper-case3");
  plan->excludes(profile);
  cmd->add_option("--vehicle", o->vehicle_path, "Vehicle profile YAML (geometry, firmware units, PID gains)")->required();
  cmd->add_option("--model", o->model, "EDS for --profile: exact (rigid body) or paper (eq. 4)")->capture_default_str();
  cmd->add_option("--speed", o->speed_mps, "Body speed for --profile, m/s")->capture_default_str();
  cmd->add_option("--rate", o->rate_hz, "SETPOINTs per second")->capture_default_str();
  cmd->add_option("--valid-ms", o->valid_ms, "Validity of each SETPOINT; the firmware stops when it runs out (0: off)")
      ->capture_default_str();
  cmd->add_option("--watchdog-ms", o->watchdog_ms, "Watchdog sent in CONFIG, 20 to 2000 ms")->capture_default_str();
  cmd->add_option("--boot-timeout-ms", o->boot_timeout_ms, "Wait this long for the firmware's first HEARTBEAT")->capture_default_str();
  cmd->add_option("--reconnect-timeout-ms", o->reconnect_timeout_ms, "Retry a vanished port this long")->capture_default_str();
  cmd->add_option("--homing-timeout-ms", o->homing_timeout_ms, "Wait this long while the firmware homes its steering")
      ->capture_default_str();
  cmd->add_option("--duration", o->duration_s, "Stream only the first this many seconds");
  cmd->add_option("--log", o->log_path, "CSV of every frame and event with host timestamps (docs/formats.md)");
  cmd->add_flag("--quiet", o->quiet, "No progress on stderr");
  cmd->add_flag("--closed-loop", o->closed_loop,
                "Follow the --plan with the tracker on the firmware's wheel odometry (TELEMETRY) instead of replaying it");
  cmd->add_option("--controller", o->controller, "With --closed-loop: " + controller_help())->capture_default_str();
  cmd->add_option("--gain", o->gains, "With --closed-loop: " + gain_help());
  cmd->add_option("--pose-udp", o->pose_udp,
                  "With --closed-loop: [HOST:]PORT receiving UDP poses 'x_m y_m yaw_rad' in the plan's frame (docs/formats.md); "
                  "odometry is reset to each");
  cmd->add_flag("--pose-bind-nonlocal", o->pose_bind_nonlocal,
                "With --pose-udp HOST:PORT and no --pose-key: allow a HOST other than loopback (unauthenticated poses from the network; "
                "a warning is printed)");
  cmd->add_option("--pose-key", o->pose_key_path,
                  "For --pose-udp: accept only datagrams authenticated with this HMAC-SHA256 key (a file of 64 to 128 hex digits, "
                  "mode 600; docs/formats.md)");
  cmd->add_option("--pose-auth-window-ms", o->pose_auth_window_ms,
                  "With --pose-key: how far a datagram's counter (the sender's clock) may be from this machine's clock")
      ->capture_default_str();
  cmd->add_option(
      "--obstacle-udp", o->obstacle_udp,
      "With --closed-loop: obstacle reports from UDP datagrams at [HOST:]PORT (HOST 127.0.0.1 by default; docs/formats.md, "
      "\"Obstacle input\"); the robot stops the vehicle profile's safety.obstacle_margin_m before one on its path, or with --field "
      "dodges one in a lane where the lane leaves room, or replans round one in a headland or on a transit");
  cmd->add_flag("--obstacle-bind-nonlocal", o->obstacle_bind_nonlocal,
                "With --obstacle-udp HOST:PORT and no key: allow a HOST other than loopback (unauthenticated obstacles from the network)");
  cmd->add_option("--obstacle-key", o->obstacle_key_path,
                  "With --obstacle-udp: authenticate each datagram with HMAC-SHA256 under this key file (default: the --pose-key file)");
  cmd->add_option("--field", o->field_path,
                  "The plan's field: with --obstacle-udp, obstacles that do not meet its boundary are refused (default: the plan's "
                  "bounding box grown by 20 m) and one in a lane is dodged where the lane leaves room (docs/planner.md, \"Replanning "
                  "round an obstacle\"); with --resume, the rest is planned on it");
  cmd->add_flag("--no-dodge", o->no_dodge,
                "With --obstacle-udp and --field: never dodge or replan, stop before every obstacle on the path");
  cmd->add_option("--progress", o->progress_path,
                  "With --closed-loop: record the lanes driven in this file while streaming, replaced whole each time (docs/formats.md, "
                  "\"Progress file\")");
  cmd->add_option("--resume", o->resume_path,
                  "With --closed-loop and --field: plan the lanes this progress file has not done, from the robot's last pose, and stream "
                  "that, recording on in the same file (or --progress)");
  cmd->add_option("--pose-format", o->pose_format, "For --pose-udp: " + described(inputs::kPoseFormats))->capture_default_str();
  cmd->add_option("--pose-timeout", o->pose_timeout_s,
                  "For --pose-udp: end the run (STOP, exit 4) when no pose has been accepted for this long, s, from the start or "
                  "since the last; 0: never")
      ->capture_default_str();
  cmd->add_option("--svg", o->svg_path, "With --closed-loop: the plan and the path driven on odometry, .svg or .png");
  cmd->footer(
      "Exit codes: 0 end of plan, 2 bad input, 3 the plan exceeds the vehicle's limits,\n"
      "4 link error (no firmware, port lost, E-stop, external poses rejected as jumps or silent; STOP was attempted and the log is kept),\n"
      "130 stopped by Ctrl-C.");
  return [o] { return run_stream(*o); };
}

}  // namespace rowpilot::cli
