// The plan's report as text: what `rowpilot plan` prints and the Python
// package's PlanReport carries (docs/planner.md, "The report").

#include "rowpilot/pipeline/plan_report.hpp"

#include <algorithm>
#include <map>
#include <utility>
#include <vector>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/core/format.hpp"

namespace rowpilot::pipeline {

using planner::Plan;

std::string explain(const Plan& plan) {
  std::string out;
  for (std::size_t i = 0; i < plan.transitions.size(); ++i) {
    const planner::PlannedTransition& pt = plan.transitions[i];
    out += "transition " + std::to_string(i + 1) + ": " + pt.from + " -> " + pt.to +
           (pt.into_corridor ? " (driven through as a corridor)" : "") + "\n";
    if (pt.retrace_lane) out += "    first back out of " + pt.from + " in reverse: it ends blocked\n";
    for (std::size_t k = 0; k < pt.plan.candidates.size(); ++k) {
      const planner::Candidate& c = pt.plan.candidates[k];
      const bool won = pt.plan.chosen && *pt.plan.chosen == k;
      out += std::string(won ? "  * " : "    ") + std::string(to_string(c.family));
      out += std::string(10 - std::min<std::size_t>(9, to_string(c.family).size()), ' ');
      out += fixed(c.time_s, 2) + " s  " + fixed(c.length_m, 2) + " m  depth " + fixed(c.depth_m, 2) + " m  " + std::to_string(c.stops) +
             " stops  " + c.variant + (c.feasible ? "" : "  -- " + c.why_not) + "\n";
    }
    out += "    " + pt.plan.reason + "\n";
    // Row-end hazards that ruled candidates out decided the choice.
    const auto by_anchors = std::count_if(pt.plan.candidates.begin(), pt.plan.candidates.end(), [](const planner::Candidate& c) {
      return !c.feasible && c.blocker && c.blocker->kind == planner::Blocker::Kind::anchor;
    });
    const auto by_policy = std::count_if(pt.plan.candidates.begin(), pt.plan.candidates.end(),
                                         [](const planner::Candidate& c) { return c.breaks_reverse_policy; });
    if (by_policy > 0) {
      out += "    the reverse policy ruled out " + std::to_string(by_policy) + (by_policy == 1 ? " candidate" : " candidates") + "\n";
    }
    if (by_anchors > 0) {
      out += "    the anchors decided it: " + std::to_string(by_anchors) + (by_anchors == 1 ? " candidate" : " candidates") +
             " would touch an anchor post or wire (named above)\n";
    }
  }
  return out;
}

std::string smoothing_report(const planner::SmoothResult& r, bool every_run) {
  const auto row = [](const std::string& name, double a, double b, int decimals, const std::string& unit) {
    return "  " + name + std::string(22 - name.size(), ' ') + pad(fixed(a, decimals), 10) + pad(fixed(b, decimals), 10) + "  " + unit +
           "\n";
  };
  const auto rates = [](const planner::PathStats& s) {
    std::string o;
    for (double v : s.peak_steer_rate_radps) o += (o.empty() ? "" : "/") + fixed(rad_to_deg(v), 0);
    return o;
  };
  std::string out = "smoothing: " + std::to_string(r.runs_smoothed) + " runs smoothed, " + std::to_string(r.runs_needing_none) +
                    " needed none (straight, short, crab, pivot or followed as planned), " + std::to_string(r.runs_refused) +
                    " refused (kept as planned)\n";
  // The refusals by reason, the most frequent first.
  std::vector<std::pair<int, std::string>> reasons;
  for (const auto& [reason, n] : r.refused_because) reasons.emplace_back(-n, reason);
  std::sort(reasons.begin(), reasons.end());
  std::string why;
  for (const auto& [n, reason] : reasons) why += (why.empty() ? "  refused: " : ", ") + std::to_string(-n) + " " + reason;
  if (!why.empty()) out += why + "\n";
  out += "                            before     after\n";
  out += row("max |curvature|", r.before.max_curvature_1pm, r.after.max_curvature_1pm, 3, "1/m");
  out += row("max |dcurvature/ds|", r.before.max_curvature_rate_1pm2, r.after.max_curvature_rate_1pm2, 2, "1/m^2 (in motion)");
  out += row("min clearance", r.before.min_clearance_m, r.after.min_clearance_m, 3, "m (beyond the margin)");
  out += row("length", r.before.length_m, r.after.length_m, 1, "m");
  out += row("time to drive", r.before.duration_s, r.after.duration_s, 1, "s");
  out += row("stops", r.before.stops, r.after.stops, 0, "");
  out += "  peak steering rate    " + rates(r.before) + " -> " + rates(r.after) + " deg/s (fl/fr/rl/rr; limit " +
         fixed(rad_to_deg(r.after.steer_rate_limit_radps), 0) + ")\n";
  out += "  peak steering accel   " + fixed(rad_to_deg(r.before.peak_steer_accel_radps2), 0) + " -> " +
         fixed(rad_to_deg(r.after.peak_steer_accel_radps2), 0) + " deg/s^2 (the fastest wheel, in motion; limit " +
         fixed(rad_to_deg(r.after.steer_accel_limit_radps2), 0) + ")\n";
  if (!r.solver.empty()) out += "  " + r.solver + "\n";
  if (every_run) {
    for (const std::string& n : r.notes) out += "  " + n + "\n";
  }
  return out;
}

namespace {

// Where the plan left the route's order, and the lanes it skipped.
std::string notes(const Plan& plan) {
  std::string out;
  for (const std::string& n : plan.notes) out += "  note: " + n + "\n";
  for (const planner::SkippedLane& k : plan.trajectory.skipped_lanes) out += "  skipped " + k.lane + ": " + k.reason + "\n";
  return out;
}

// The lane-to-lane transitions' timings, or the transits'.
std::vector<TransitionTiming> timings_of(const Plan& plan, const planner::MotionModel& model, bool transits) {
  const planner::Trajectory& t = plan.trajectory;
  const planner::MotionModel bound_model = transits ? model.for_transits() : model;  // the bounds at the cap of what is timed
  // The stretches of transition and transit samples, each with the lane it leads to, and the lane speed.
  struct Stretch {
    int lane_id;
    double t0, t1;
  };
  std::vector<Stretch> stretches;
  double lane_speed = 0.0;
  for (std::size_t i = 1; i < t.samples.size(); ++i) {
    const planner::TrajectorySample &a = t.samples[i - 1], &b = t.samples[i];
    if (b.kind == planner::SegmentKind::lane) lane_speed = std::max(lane_speed, b.speed_mps);
    if (b.kind == planner::SegmentKind::lane) continue;
    if (a.kind != planner::SegmentKind::lane && a.lane_id == b.lane_id && !stretches.empty()) {
      stretches.back().t1 = b.t_s;
    } else {
      stretches.push_back({b.lane_id, a.t_s, b.t_s});
    }
  }
  // The first sample of the lane entered ends the transition.
  for (Stretch& st : stretches) {
    const auto next =
        std::upper_bound(t.samples.begin(), t.samples.end(), st.t1, [](double v, const planner::TrajectorySample& q) { return v < q.t_s; });
    if (next != t.samples.end() && next->kind == planner::SegmentKind::lane) st.t1 = next->t_s;
  }
  std::vector<TransitionTiming> out;
  std::size_t next = 0;
  for (std::size_t i = 0; i < plan.transitions.size(); ++i) {
    const planner::PlannedTransition& pt = plan.transitions[i];
    const int to = pt.to_lane ? static_cast<int>(*pt.to_lane) : -1;
    std::size_t j = next;
    while (j < stretches.size() && stretches[j].lane_id != to) ++j;
    if (j == stretches.size()) continue;
    const bool through_corridor = pt.into_corridor || (i > 0 && plan.transitions[i - 1].into_corridor);
    if (!through_corridor) next = j + 1;
    // A cursor backed out of or turned round in a lane is an out-and-back visit: retrace_lane is set.
    const bool direct = !pt.retrace_lane && !through_corridor;
    const bool wanted = transits ? pt.transit : pt.from_lane && pt.to_lane && !pt.transit;
    if (!direct || !wanted || !pt.plan.chosen) continue;
    out.push_back({i, pt.plan.candidates[*pt.plan.chosen].time_s, stretches[j].t1 - stretches[j].t0,
                   planner::transition_lower_bound(pt.request, bound_model, lane_speed)});
  }
  return out;
}

}  // namespace

std::vector<TransitionTiming> lane_transition_timings(const Plan& plan, const planner::MotionModel& model) {
  return timings_of(plan, model, false);
}

std::vector<TransitionTiming> transit_timings(const Plan& plan, const planner::MotionModel& model) { return timings_of(plan, model, true); }

TimingTotals totals(const std::vector<TransitionTiming>& timings) {
  TimingTotals s;
  for (const TransitionTiming& x : timings) {
    ++s.count;
    s.time_s += x.time_s;
    s.driven_s += x.driven_s;
    s.bound_s += x.bound.time_s;
    const double r = x.bound.time_s > 0.0 ? x.time_s / x.bound.time_s : 0.0;
    if (r > s.worst_ratio) s.worst_ratio = r, s.worst = x.index;
  }
  return s;
}

std::string summary(const Plan& plan, const maps::FieldLayout& layout, const planner::MotionModel& model, double planning_s) {
  const planner::Trajectory& t = plan.trajectory;
  std::map<std::string, int> families;
  int ompl = 0;
  for (const planner::PlannedTransition& pt : plan.transitions) {
    if (pt.plan.chosen) ++families[std::string(to_string(pt.plan.candidates[*pt.plan.chosen].family))];
    if (pt.plan.used_ompl) ++ompl;
  }
  double lane_m = 0.0, lane_s = 0.0, transit_m = 0.0, transit_top = 0.0;
  for (std::size_t i = 1; i < t.samples.size(); ++i) {
    const planner::TrajectorySample& q = t.samples[i];
    const double ds = q.s_m - t.samples[i - 1].s_m;
    if (q.kind == planner::SegmentKind::lane) lane_m += ds, lane_s += q.t_s - t.samples[i - 1].t_s;
    if (q.kind == planner::SegmentKind::transit) transit_m += ds, transit_top = std::max(transit_top, q.speed_mps);
  }
  const TimingTotals tt = totals(transit_timings(plan, model));
  std::string transit;
  if (tt.count > 0) {
    transit = "  transits (from the start, to the end, between regions): " + std::to_string(tt.count) + ", planned in " +
              fixed(tt.time_s, 1) + " s, " + fixed(tt.ratio(), 2) + " x their kinematic lower bound of " + fixed(tt.bound_s, 1) + " s; " +
              fixed(transit_m, 1) + " m at up to " + fixed(transit_top, 2) + " m/s\n";
  }
  std::string fam;
  for (const auto& [name, n] : families) fam += (fam.empty() ? "" : ", ") + std::to_string(n) + " " + name;
  const planner::ReverseStats back = planner::reverse_stats(t);
  const std::string reversing = "  reversing: " + fixed(back.lanes_m, 1) + " m in lanes, " + fixed(back.transitions_m, 1) +
                                " m in transitions, longest stretch " + fixed(back.longest_m, 1) +
                                " m (from t = " + fixed(back.longest_from_s, 1) + " s); allowed " + describe_with_origin(plan.driving) +
                                "\n";
  const TimingTotals lt = totals(lane_transition_timings(plan, model));
  std::string bound;
  if (lt.count > 0) {
    const planner::PlannedTransition& w = plan.transitions[lt.worst];
    bound = "  lane to lane: " + std::to_string(lt.count) + " transitions, planned in " + fixed(lt.time_s, 1) + " s, " +
            fixed(lt.ratio(), 2) + " x their kinematic lower bound of " + fixed(lt.bound_s, 1) + " s (worst " + fixed(lt.worst_ratio, 2) +
            " x, " + w.from + " -> " + w.to + "); driven in " + fixed(lt.driven_s, 1) + " s beyond the lanes' ends\n";
  }
  bound += transit;
  return "plan: " + std::to_string(plan.route.size()) + " of " + std::to_string(layout.lanes.size()) + " lanes, " +
         std::to_string(plan.transitions.size()) + " transitions (" + fam + ")\n" + bound + "  length " + fixed(t.length_m(), 1) + " m (" +
         fixed(lane_m, 1) + " m in lanes), time " + fixed(t.duration_s(), 1) + " s (" + fixed(lane_s, 1) + " s in lanes), " +
         std::to_string(t.samples.size()) + " samples\n" + reversing + "  OMPL searched " + std::to_string(ompl) +
         " transitions; planned in " + fixed(planning_s, 2) + " s\n" + notes(plan);
}

}  // namespace rowpilot::pipeline
