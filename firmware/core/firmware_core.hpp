#pragma once
// The hardware-independent part of the Mega firmware: frame handling,
// watchdog and setpoint validity, the wheel-speed PID loops, the steering's
// step generation, and telemetry. Freestanding C++14 (avr-gcc 5 and the host
// compiler): no heap, no exceptions, no library beyond link/protocol/.
// The AVR main (firmware/avr/main.cpp) feeds it bytes, encoder counts and
// time, and drives the pins from what it returns; the host unit-tests it.
//
// Units are the wire's (docs/protocol.md): speeds in encoder counts per tick
// x 16, steering in stepper steps, gains in Q0.16 duty per count per tick.

#include "rowpilot/link/protocol/messages.hpp"

namespace rowpilot {
namespace firmware {

namespace p = link::protocol;

// A byte ring buffer of 256 bytes with 8-bit indices, which the AVR reads and
// writes atomically: one producer and one consumer (an ISR and the main loop)
// need no lock.
class Ring {
 public:
  bool push(uint8_t b) {
    const uint8_t next = static_cast<uint8_t>(head_ + 1);
    if (next == tail_) return false;  // full: the byte is dropped, as a UART would
    data_[head_] = b;
    head_ = next;
    return true;
  }
  bool pop(uint8_t& b) {
    if (tail_ == head_) return false;
    b = data_[tail_];
    tail_ = static_cast<uint8_t>(tail_ + 1);
    return true;
  }
  bool empty() const { return head_ == tail_; }

 private:
  volatile uint8_t head_ = 0, tail_ = 0;
  uint8_t data_[256] = {};
};

// Discrete PID on counts per tick (x16), with anti-windup by conditional
// integration: the integral only grows while the output is not saturated.
struct Pid {
  float integral = 0.0f;
  float last_error = 0.0f;
  // Returns the duty in [-limit, limit]; dt in seconds.
  float step(float error_counts, float dt, float kp, float ki, float kd, float limit) {
    const float deriv = (error_counts - last_error) / dt;
    last_error = error_counts;
    const float candidate = integral + error_counts * dt;
    const float unsat = kp * error_counts + ki * candidate + kd * deriv;
    if (unsat <= limit && unsat >= -limit) integral = candidate;
    float out = kp * error_counts + ki * integral + kd * deriv;
    if (out > limit) out = limit;
    if (out < -limit) out = -limit;
    return out;
  }
  void reset() { integral = 0.0f, last_error = 0.0f; }
};

// Acceleration-limited step planning for one steering axis. plan() runs in
// the main loop (250 Hz): from the axis's position it sets the speed, braking
// in time to stop at the target (v^2 <= 2 a d). The pulses themselves come
// from a fixed-rate timer ISR as a phase accumulator (phase_increment), which
// needs no floating point. At the target the axis stops at once from the
// braking speed there (sqrt(2 a) steps/s for the last step: 220 steps/s at
// 24,000 steps/s^2), well under a stepper's start-stop speed.
//
// A streamed target moves: SETPOINTs arrive every period with the angle a
// little further on. follow() gives the target with the rate at which it
// moves (from the last two SETPOINTs) and the period; until the next one the
// planner follows the target moved on at that rate (for at most that
// period), at the target's rate plus the braking speed to it. A target that
// moves within the rate and acceleration limits is then followed a few
// steps behind, instead of the v^2 / (2 a) a still target's braking curve
// lags a moving one by (11 degrees at 90 deg/s and 360 deg/s^2). A moving
// target stops at the end of CONFIG's range, and the axis brakes for that
// end (v^2 <= 2 a d to it), so that it never runs past the range.
class StepPlanner {
 public:
  float plan(int32_t position, float dt, float max_rate, float max_accel) {
    // The target has moved as far as it will before the next: a still one there.
    if (rate_ != 0.0f && ahead_ >= hold_) {
      const float end = static_cast<float>(target_) + rate_ * hold_;
      target_ = static_cast<int32_t>(end < 0.0f ? end - 0.5f : end + 0.5f);
      rate_ = 0.0f;
    }
    const bool moving = rate_ != 0.0f;
    if (!moving && position == target_ && velocity_ == 0.0f) return 0.0f;  // idle: no floating point
    if (moving) ahead_ = ahead_ + dt < hold_ ? ahead_ + dt : hold_;
    const float to_go = static_cast<float>(target_) + rate_ * ahead_ - static_cast<float>(position);
    const float dist = to_go < 0.0f ? -to_go : to_go;
    const float dir = to_go > 0.0f ? 1.0f : (to_go < 0.0f ? -1.0f : 0.0f);
    float v_goal = rate_ + dir * __builtin_sqrtf(2.0f * max_accel * dist);
    if (moving) {
      const float room = rate_ > 0.0f ? static_cast<float>(hi_ - position) : static_cast<float>(position - lo_);
      const float v_end = room > 0.0f ? __builtin_sqrtf(2.0f * max_accel * room) : 0.0f;
      if (rate_ > 0.0f && v_goal > v_end) v_goal = v_end;
      if (rate_ < 0.0f && v_goal < -v_end) v_goal = -v_end;
    }
    if (v_goal > max_rate) v_goal = max_rate;
    if (v_goal < -max_rate) v_goal = -max_rate;
    const float dv = max_accel * dt;
    if (velocity_ < v_goal) velocity_ = velocity_ + dv > v_goal ? v_goal : velocity_ + dv;
    if (velocity_ > v_goal) velocity_ = velocity_ - dv < v_goal ? v_goal : velocity_ - dv;
    if (!moving && position == target_) velocity_ = 0.0f;
    return velocity_;
  }
  // A still target (homing, a clamped range).
  void set_target(int32_t t) { follow(t, 0.0f, 0.0f, t, t); }
  // A streamed target t in [lo, hi] moving at rate_steps_s until the next,
  // for at most hold_s and no further than lo or hi.
  void follow(int32_t t, float rate_steps_s, float hold_s, int32_t lo, int32_t hi) {
    if (rate_steps_s != 0.0f) {
      const float room = static_cast<float>((rate_steps_s > 0.0f ? hi : lo) - t) / rate_steps_s;
      if (room < hold_s) hold_s = room;
    }
    target_ = t, rate_ = hold_s > 0.0f ? rate_steps_s : 0.0f, hold_ = hold_s, ahead_ = 0.0f, lo_ = lo, hi_ = hi;
  }
  // Stops at once where the axis is (at a homing speed, under a stepper's
  // start-stop speed).
  void halt(int32_t position) { set_target(position), velocity_ = 0.0f; }
  int32_t target() const { return target_; }
  float velocity() const { return velocity_; }
  bool arrived(int32_t position) const { return rate_ == 0.0f && position == target_ && velocity_ == 0.0f; }

 private:
  int32_t target_ = 0;
  float velocity_ = 0.0f;
  float rate_ = 0.0f;        // steps/s the target moves at
  float hold_ = 0.0f;        // s it moves for
  float ahead_ = 0.0f;       // s it has moved for
  int32_t lo_ = 0, hi_ = 0;  // the range a moving target stops at
};

// Q16 steps per ISR tick for a speed in steps/s.
inline int32_t phase_increment(float steps_per_s, float isr_hz) { return static_cast<int32_t>(steps_per_s / isr_hz * 65536.0f); }

// One wheel's encoder over one control tick, as the AVR measured it: the
// signed A edges of the tick, and, while edge timing is on for the wheel, the
// free-running timer's count at the tick's last rising A edge with the
// number of the tick's edges up to and including it, and the timer's count
// at the tick's end.
struct EdgeWindow {
  int16_t edges = 0;
  bool stamped = false;        // a rising A edge was timed in this tick
  uint16_t stamp = 0;          // timer count at the last timed edge
  int16_t edges_at_stamp = 0;  // of `edges`, those up to and including that one
  uint16_t end = 0;            // timer count at the end of the tick
  bool gap = false;            // the tick before this one was missed
};

// Speed from the encoder, in A edges per tick: counted per tick at speed,
// and from edge timing at low speed (the M/T method: the edges between two
// timed rising A edges over the time between them, so the measurement is as
// fine as the timer whatever the speed, and A's duty cycle and the A/B phase
// error cancel). Timing costs interrupt time on every edge, so it is only on
// below kTimingOnEdges and switched off above kTimingOffEdges (hysteresis):
// at the robot's top speed the pin-change interrupt does no timing at all.
// Between rising edges the estimate is bounded by what the time since the
// last one allows (a wheel faster than that would have given an edge). The
// timer is 16 bits: a reference older than kMaxRefTicks is dropped.
class EdgeSpeed {
 public:
  static constexpr float kTimingOnEdges = 24.0f;
  static constexpr float kTimingOffEdges = 40.0f;
  static constexpr uint8_t kMaxRefTicks = 25;  // 250 ms: under the 16-bit wrap at 4 us per count

  // timer_per_tick: the timer's counts in one tick (2,500 at 4 us and 100 Hz).
  float update(const EdgeWindow& w, float timer_per_tick) {
    if (w.gap || !timing_) have_ref_ = false, ref_age_ = 0, since_ref_ = 0;
    float est = static_cast<float>(w.edges);
    if (!timing_) {
      // Counted: what the tick saw.
    } else if (w.stamped) {
      const int16_t n = static_cast<int16_t>(since_ref_ + w.edges_at_stamp);
      if (have_ref_) {
        const uint16_t dt = static_cast<uint16_t>(w.stamp - ref_);
        if (dt != 0) est = static_cast<float>(n) * timer_per_tick / static_cast<float>(dt);
      } else if (ref_age_ > kMaxRefTicks) {
        est = static_cast<float>(n) / static_cast<float>(ref_age_);  // slower than the timer spans
      }
      // M/T never strays from the count by more than the count's own
      // quantisation; a bounce or a missed edge would.
      const float lo = static_cast<float>(w.edges) - 2.0f, hi = static_cast<float>(w.edges) + 2.0f;
      est = est < lo ? lo : (est > hi ? hi : est);
      ref_ = w.stamp;
      since_ref_ = static_cast<int16_t>(w.edges - w.edges_at_stamp);
      have_ref_ = true;
      ref_age_ = 0;
    } else {
      since_ref_ = static_cast<int16_t>(since_ref_ + w.edges);
      if (ref_age_ < 255) ++ref_age_;
      if (have_ref_ && ref_age_ > kMaxRefTicks) have_ref_ = false;
      if (have_ref_) {
        // No rising edge since ref_: at most two edges in that time.
        const uint16_t age = static_cast<uint16_t>(w.end - ref_);
        const float bound = age == 0 ? 2.0f : 2.0f * timer_per_tick / static_cast<float>(age);
        est = estimate_ > bound ? bound : (estimate_ < -bound ? -bound : estimate_);
      } else if (ref_age_ > kMaxRefTicks) {
        est = 0.0f;  // below what the timer measures (two edges in 250 ms)
      }
    }
    estimate_ = est;
    const float mag = est < 0.0f ? -est : est;
    if (mag < kTimingOnEdges)
      timing_ = true;
    else if (mag > kTimingOffEdges)
      timing_ = false;
    return est;
  }
  // Whether the pin-change interrupt should time this wheel's edges.
  bool timing() const { return timing_; }
  float estimate() const { return estimate_; }

 private:
  bool timing_ = true;  // at rest at power-up
  bool have_ref_ = false;
  uint16_t ref_ = 0;
  int16_t since_ref_ = 0;  // edges after the reference edge
  uint8_t ref_age_ = 0;    // ticks since the reference edge (saturating)
  float estimate_ = 0.0f;
};

// What the firmware knows before any CONFIG: its periods and fault
// thresholds, and whether home switches are fitted. Everything that moves the
// robot (gains, limits, rates, the steering range) comes only from CONFIG:
// until one is accepted, nothing moves.
struct CoreDefaults {
  uint16_t watchdog_ms = 200;  // until CONFIG: keeps the "watchdog" fault meaningful
  bool home_switches = false;  // home the steering after the first valid CONFIG
  uint16_t telemetry_period_ms = 20;
  uint16_t heartbeat_period_ms = 1000;
  float tick_hz = static_cast<float>(link::protocol::kControlTickHz);
  // Stall: the PID's output at its limit while the wheel turns slower than
  // this for this long stops every motor (fault bit 2) until a STOP.
  float stall_counts_per_tick = 2.0f;  // 0.017 m/s on the prototype
  uint16_t stall_ms = 500;
  // Encoder fault (bit 3), also until a STOP: a count rate no wheel reaches
  // (noise on the lines; the prototype's 5 m/s is 588 counts per tick), or a
  // wheel driven against its motion by a quarter of the output limit or more
  // that does not slow down for this long (A and B swapped: the loop's
  // feedback is positive and the wheel runs away).
  float encoder_max_counts_per_tick = static_cast<float>(link::protocol::kMaxPlausibleCountsPerTick);
  uint16_t encoder_against_ms = 300;
  // Homing (HomingAxis): seek fast, pull off, locate the switch's edge slowly.
  float home_seek_steps_s = 3000.0f;   // 45 deg/s at the module
  float home_locate_steps_s = 250.0f;  // about one step per 250 Hz planning period
  int32_t home_span_steps = 24000;     // one module turn: 200 steps x 1/8 microstepping x 1:15
  int32_t home_pull_off_steps = 200;   // past the switch's opening: more than the seek's braking distance (188 steps)
};

// Homing of one steering axis, as the main loop's step planning runs it (no
// blocking: frames and heartbeats go on meanwhile). The switch closes on the
// negative side of home (a flag over the negative half, or a lever there).
//  1. seek: toward negative at the seek rate until the switch closes, for at
//     most one module turn;
//  2. pull off: brake, then move toward positive until the switch opens
//     (for at most one module turn) and on by the pull-off distance;
//  3. locate: toward negative at the locate rate (a stepper starts and stops
//     there at once) until the switch closes: that position is step 0.
// The switch is read at the planning rate, so the edge is known to within
// the steps of one period (one at 250 steps/s and 250 Hz).
// A switch that never closes (or never opens) fails the axis: it stops where
// it is (after a whole turn, its power-up angle) and counts from there.
class HomingAxis {
 public:
  enum class State : uint8_t { off, seek, pull_off, locate, homed, failed };
  struct Step {
    float rate = 0.0f;  // the planner's speed limit for this period
    bool zero = false;  // the axis is at home (or gave up) now: this position becomes step 0
  };

  void begin() { state_ = State::seek, started_ = false; }
  // Gives up where it is (an E-stop): the axis counts from its power-up position.
  void abort() {
    if (busy()) state_ = State::failed;
  }
  State state() const { return state_; }
  bool busy() const { return state_ == State::seek || state_ == State::pull_off || state_ == State::locate; }

  // One planning period: the axis's position, whether its switch is closed,
  // the planner to steer; returns the rate to plan at and whether to zero.
  Step plan(int32_t position, bool closed, StepPlanner& planner, const CoreDefaults& d) {
    Step out;
    switch (state_) {
      case State::seek:
        if (!started_) started_ = true, planner.set_target(position - d.home_span_steps);
        if (closed) {
          state_ = State::pull_off, opened_ = false;
          planner.set_target(position + d.home_span_steps);
        } else if (planner.arrived(position)) {
          return fail(planner);
        }
        out.rate = d.home_seek_steps_s;
        return out;
      case State::pull_off:
        if (!opened_ && !closed) opened_ = true, planner.set_target(position + d.home_pull_off_steps);
        if (planner.arrived(position)) {
          if (!opened_ || closed) return fail(planner);  // never opened within a turn, or closed again
          state_ = State::locate;
          planner.set_target(position - 4 * d.home_pull_off_steps);
        }
        out.rate = d.home_seek_steps_s;
        return out;
      case State::locate:
        if (closed) {
          state_ = State::homed;
          planner.halt(0);
          out.zero = true;
          return out;
        }
        if (planner.arrived(position)) return fail(planner);
        out.rate = d.home_locate_steps_s;
        return out;
      case State::off:
      case State::homed:
      case State::failed:
        return out;
    }
    return out;
  }

 private:
  Step fail(StepPlanner& planner) {
    state_ = State::failed;
    planner.halt(0);
    Step out;
    out.zero = true;
    return out;
  }

  State state_ = State::off;
  bool started_ = false;
  bool opened_ = false;
};

class Core {
 public:
  explicit Core(const CoreDefaults& d = CoreDefaults{})
      : d_(d),
        watchdog_ms_(d.watchdog_ms),
        stall_ticks_limit_(ticks_of(d.stall_ms, d.tick_hz)),
        against_ticks_limit_(ticks_of(d.encoder_against_ms, d.tick_hz)) {}

  // One byte from the UART at now_ms.
  void receive(uint8_t byte, uint32_t now_ms) {
    const p::DecodeStatus s = decoder_.feed(byte);
    switch (s) {
      case p::DecodeStatus::incomplete:
      case p::DecodeStatus::empty:
        return;
      case p::DecodeStatus::frame:
        ++frames_received_;
        handle(decoder_.frame(), now_ms);
        return;
      default: {
        ++decode_errors_;
        const p::ErrorCode code = p::error_code_of(s);
        uint16_t& count = error_counts_[static_cast<uint8_t>(code)];
        if (count < 0xFFFF) ++count;
        send(p::to_frame(p::ErrorReport{code, count}, seq_++));
      }
    }
  }

  // The watchdog, the setpoint validity, and the periodic frames, at now_ms.
  void poll(uint32_t now_ms) {
    if (now_ms - last_valid_rx_ms_ > watchdog_ms_ && (faults_ & p::kFaultWatchdog) == 0) stop_motors(p::kFaultWatchdog);
    if (expiry_ && static_cast<int32_t>(now_ms - expires_ms_) > 0) stop_motors(p::kFaultExpired);
    if (static_cast<int32_t>(now_ms - next_heartbeat_ms_) >= 0) {
      send(p::to_frame(p::Heartbeat{now_ms}, seq_++));
      next_heartbeat_ms_ = next_on_grid(next_heartbeat_ms_, d_.heartbeat_period_ms, now_ms);
    }
    if (static_cast<int32_t>(now_ms - next_telemetry_ms_) >= 0) {
      p::Telemetry t;
      for (int i = 0; i < 4; ++i) {
        t.speed_counts_x16[i] = x16_of(measured_counts_[i]);
        t.angle_steps[i] = static_cast<int16_t>(positions_[i]);
      }
      t.faults = faults_;
      t.last_seq = last_rx_seq_;
      t.time_ms = now_ms;
      t.status = static_cast<uint8_t>((received_ ? p::kStatusReceived : 0) | (estop_input_ ? p::kStatusEStopInput : 0) |
                                      (brake_ ? p::kStatusBrake : 0));
      t.stale_setpoints = stale_setpoints_;
      send(p::to_frame(t, seq_++));
      next_telemetry_ms_ = next_on_grid(next_telemetry_ms_, d_.telemetry_period_ms, now_ms);
    }
  }

  // The 100 Hz control tick: the speeds measured over the last tick in (the
  // profile's counts per tick, fractional from edge timing), duties out.
  // Stopped, the wheels brake: each wheel's speed setpoint falls from what
  // it measured at the stop to zero by CONFIG's deceleration per tick, the PID
  // following it, until the wheel is at rest. The drive is cut at once
  // instead (duty 0, and the drivers' brake input asserted where CONFIG says
  // they have one) for an encoder fault (the feedback cannot be trusted to
  // brake), an E-stop, before any CONFIG, and with a driver brake.
  void control_tick(const float counts_this_tick[4]) {
    const float dt = 1.0f / d_.tick_hz;
    bool stalled = false, encoder_fault = false;
    const bool stop = stopped();
    const bool cut =
        stop && (!configured_ || (faults_ & (p::kFaultEncoder | p::kFaultEStop)) != 0 || (flags_ & p::kConfigDriverBrake) != 0);
    brake_ = cut && (flags_ & p::kConfigDriverBrake) != 0;
    for (int i = 0; i < 4; ++i) {
      measured_counts_[i] = counts_this_tick[i];
      const float turning = counts_this_tick[i] < 0.0f ? -counts_this_tick[i] : counts_this_tick[i];
      float reference = static_cast<float>(speed_x16_[i]) / 16.0f;
      if (stop) {
        if (cut || !braking_[i]) {
          pid_[i].reset();
          duty_[i] = 0.0f;
          braking_[i] = false;
          continue;
        }
        // Braking: the ramp falls toward zero; at zero with the wheel at rest, it ends.
        const float step = static_cast<float>(brake_decel_x16_) / 16.0f;
        float& r = brake_ref_[i];
        r = r > step ? r - step : (r < -step ? r + step : 0.0f);
        if (r == 0.0f && turning < d_.stall_counts_per_tick) {
          pid_[i].reset();
          duty_[i] = 0.0f;
          braking_[i] = false;
          continue;
        }
        reference = r;
      }
      // Error in counts per tick.
      const float error = reference - counts_this_tick[i];
      duty_[i] = pid_[i].step(error, dt, kp_, ki_, kd_, limit_);
      // A blocked wheel (a stone, a rut, a seized gearbox) pins the output at
      // its limit: a hub motor held there heats up.
      const float drive = duty_[i] < 0.0f ? -duty_[i] : duty_[i];
      if (drive > 0.0f && drive >= 0.95f * limit_ && turning < d_.stall_counts_per_tick) {
        if (++stall_ticks_[i] >= stall_ticks_limit_) stalled = true;
      } else {
        stall_ticks_[i] = 0;
      }
      // Driven against its motion and not slowing down (braking would).
      const bool against = duty_[i] * counts_this_tick[i] < 0.0f && drive >= 0.25f * limit_ && turning >= d_.stall_counts_per_tick &&
                           turning + 1.0f >= last_turning_[i];
      against_ticks_[i] = against ? static_cast<uint16_t>(against_ticks_[i] + 1) : 0;
      if (against_ticks_[i] >= against_ticks_limit_ || turning > d_.encoder_max_counts_per_tick) encoder_fault = true;
      last_turning_[i] = turning;
    }
    if (stalled || encoder_fault) {
      if (stalled) stop_motors(p::kFaultStall);
      if (encoder_fault) stop_motors(p::kFaultEncoder);
      // Off at this tick; from the next the wheels brake from where they are
      // (an encoder fault cuts them, above).
      for (int i = 0; i < 4; ++i) pid_[i].reset(), duty_[i] = 0.0f, stall_ticks_[i] = 0, against_ticks_[i] = 0;
    }
  }

  // The emergency-stop input (active low on the board: pressed = true), read
  // before every control tick. Pressing it cuts the drive at that tick and
  // holds the steering where it is; the fault stays until the input is
  // released and a STOP acknowledges it.
  void set_estop(bool pressed, const int32_t positions[4]) {
    estop_input_ = pressed;
    if (!pressed || (faults_ & p::kFaultEStop) != 0) return;
    stop_motors(p::kFaultEStop);
    // Homing gives up: the steering does not move again on its own.
    for (int i = 0; i < 4; ++i) steppers_[i].halt(positions[i]), braking_[i] = false, homing_[i].abort();
  }
  bool estop_input() const { return estop_input_; }
  // Whether the drivers' brake input is to be asserted now.
  bool brake() const { return brake_; }

  // Starts homing every steering axis (HomingAxis); until every axis is
  // homed or has failed, TELEMETRY carries the homing fault and SETPOINTs
  // are refused (NACK not_now).
  void begin_homing() {
    for (int i = 0; i < 4; ++i) homing_[i].begin();
    faults_ = static_cast<uint16_t>(faults_ | p::kFaultHoming | p::kFaultNotHomed);
  }
  bool homing() const { return (faults_ & p::kFaultHoming) != 0; }
  // Whether home switches are fitted (read by the board at power-up).
  void set_home_switches(bool fitted) { d_.home_switches = fitted; }

  // The steering axes' speeds for the next dt from their positions (the
  // step ISR's counters) and their home switches (bit i: axis i's is
  // closed): phase increments for an ISR at isr_hz. Returns the axes (bit i)
  // that homing has just re-based: the caller subtracts zero_shift(i) from
  // the axis's counter (so steps taken since it read the counter are kept),
  // and the next call's positions count from there.
  uint8_t plan_steppers(const int32_t positions[4], uint8_t home_closed, float dt, float isr_hz, int32_t increments[4]) {
    uint8_t zeroed = 0;
    const bool hold = (faults_ & p::kFaultEStop) != 0;  // the steering stays where the E-stop found it
    for (int i = 0; i < 4; ++i) {
      int32_t position = positions[i];
      if (hold) {
        positions_[i] = position;
        steppers_[i].halt(position);
        increments[i] = 0;
        continue;
      }
      float rate = steer_rate_;
      if (homing()) {
        const HomingAxis::Step h = homing_[i].plan(position, ((static_cast<unsigned>(home_closed) >> i) & 1u) != 0, steppers_[i], d_);
        if (h.zero) {
          // The switch's edge is at the axis's home offset: count from there,
          // and turn straight. An axis that failed is back at its power-up
          // angle, taken as straight.
          const bool homed = homing_[i].state() == HomingAxis::State::homed;
          zeroed = static_cast<uint8_t>(zeroed | (1u << i)), position = homed ? home_offset_[i] : 0;
          zero_shift_[i] = positions[i] - position;
          steppers_[i].halt(position);
          steppers_[i].set_target(0);
        }
        rate = h.rate < steer_rate_ ? h.rate : steer_rate_;
      }
      positions_[i] = position;
      const float v = steppers_[i].plan(position, dt, rate, steer_accel_);
      increments[i] = v == 0.0f ? 0 : phase_increment(v, isr_hz);
    }
    if (homing()) {
      bool busy = false, all_homed = true;
      for (int i = 0; i < 4; ++i) {
        busy = busy || homing_[i].busy();
        all_homed = all_homed && homing_[i].state() == HomingAxis::State::homed;
      }
      if (!busy) {
        set_fault(p::kFaultHoming, false);
        set_fault(p::kFaultNotHomed, !all_homed);
      }
    }
    return zeroed;
  }
  HomingAxis::State homing_state(int i) const { return homing_[i].state(); }
  int32_t zero_shift(int i) const { return zero_shift_[i]; }
  int32_t angle_min(int i) const { return angle_min_[i]; }
  int32_t angle_max(int i) const { return angle_max_[i]; }
  bool configured() const { return configured_; }
  uint16_t stale_setpoints() const { return stale_setpoints_; }
  int32_t steer_target(int i) const { return steppers_[i].target(); }

  bool take_output(uint8_t& b) { return tx_.pop(b); }
  bool has_output() const { return !tx_.empty(); }
  float duty(int i) const { return duty_[i]; }
  uint16_t faults() const { return faults_; }
  void set_fault(uint16_t bit, bool on) { faults_ = static_cast<uint16_t>(on ? (faults_ | bit) : (faults_ & ~bit)); }
  int16_t speed_setpoint_x16(int i) const { return speed_x16_[i]; }
  uint16_t watchdog_ms() const { return watchdog_ms_; }
  uint32_t frames_received() const { return frames_received_; }
  uint32_t decode_errors() const { return decode_errors_; }
  bool stopped() const {
    return !configured_ || (faults_ & (p::kFaultWatchdog | p::kFaultExpired | p::kFaultStopped | p::kFaultHoming | kLatched)) != 0;
  }

 private:
  // Periodic frames keep their rate when the main loop comes late (they stay
  // on the grid of their period); after a stall of over a period they start
  // again from now rather than catch up in a burst.
  static uint32_t next_on_grid(uint32_t due_ms, uint16_t period_ms, uint32_t now_ms) {
    const uint32_t next = due_ms + period_ms;
    return static_cast<int32_t>(now_ms - next) >= 0 ? now_ms + period_ms : next;
  }
  // Faults that hold the motors until a STOP acknowledges them (the E-stop
  // also until its input is released).
  static constexpr uint16_t kLatched = p::kFaultStall | p::kFaultEncoder | p::kFaultEStop;
  static uint16_t ticks_of(uint16_t ms, float tick_hz) { return static_cast<uint16_t>(static_cast<float>(ms) * tick_hz / 1000.0f + 0.5f); }
  static int16_t x16_of(float counts) {
    const float v = counts * 16.0f;
    if (v >= 32767.0f) return 32767;
    if (v <= -32767.0f) return -32767;
    return static_cast<int16_t>(v < 0.0f ? v - 0.5f : v + 0.5f);
  }
  void send(const p::Frame& f) {
    uint8_t wire[p::kMaxEncoded];
    const size_t n = p::encode(f, wire, sizeof wire);
    for (size_t i = 0; i < n; ++i) tx_.push(wire[i]);
  }
  // Every wheel to stop: braking from where it is now (control_tick).
  void stop_motors(uint16_t bit) {
    if (!stopped()) {
      for (int i = 0; i < 4; ++i) brake_ref_[i] = measured_counts_[i], braking_[i] = true;
    }
    // The steering finishes at the last target it was given: a streamed one stops moving on.
    for (int i = 0; i < 4; ++i) speed_x16_[i] = 0, steppers_[i].set_target(steppers_[i].target());
    faults_ = static_cast<uint16_t>(faults_ | bit);
    expiry_ = false;
  }
  void nack(const p::Frame& f, p::NackReason why) { send(p::to_frame(p::Nack{f.type, f.seq, why}, seq_++)); }
  // A SETPOINT older than (or the same as) the last applied one, within half
  // the sequence space: a replay or a duplicate.
  bool stale(uint16_t seq) const {
    const uint16_t ahead = static_cast<uint16_t>(seq - last_applied_seq_);  // modulo 65536
    return have_applied_ && (ahead == 0 || ahead >= 0x8000u);
  }
  void apply(const p::Config& c) {
    kp_ = p::gain_of_q16(c.kp_q16);
    ki_ = p::gain_of_q16(c.ki_q16);
    kd_ = p::gain_of_q16(c.kd_q16);
    limit_ = static_cast<float>(c.output_limit_pct) / 100.0f;
    watchdog_ms_ = c.watchdog_ms;
    steer_rate_ = c.steer_rate_steps_s;
    steer_accel_ = c.steer_accel_steps_s2;
    for (int i = 0; i < 4; ++i) {
      angle_min_[i] = c.angle_min_steps[i], angle_max_[i] = c.angle_max_steps[i], home_offset_[i] = c.home_offset_steps[i];
      // The step planner never aims past the range, whatever was accepted before.
      const int32_t t = steppers_[i].target();
      if (!homing()) steppers_[i].set_target(t < angle_min_[i] ? angle_min_[i] : (t > angle_max_[i] ? angle_max_[i] : t));
    }
    brake_decel_x16_ = c.brake_decel_x16;
    flags_ = c.flags;
    // A CONFIG starts a session: the next SETPOINT is taken whatever its seq.
    have_applied_ = false;
    const bool first = !configured_;
    configured_ = true;
    faults_ = static_cast<uint16_t>(faults_ & ~p::kFaultConfig);
    if (first && d_.home_switches) begin_homing();
  }
  void handle(const p::Frame& f, uint32_t now_ms) {
    last_rx_seq_ = f.seq;
    received_ = true;
    switch (f.type) {
      case p::FrameType::setpoint: {
        p::Setpoint s;
        if (!p::parse(f, s)) return nack(f, p::NackReason::out_of_range);
        // Not before a CONFIG, nor while the steering homes (it moves on its
        // own), nor after a stall, an encoder fault or an E-stop until a STOP
        // has acknowledged it.
        if (!configured_ || (faults_ & (p::kFaultHoming | kLatched)) != 0) return nack(f, p::NackReason::not_now);
        if (stale(f.seq)) {
          if (stale_setpoints_ < 0xFFFF) ++stale_setpoints_;
          return;
        }
        for (int i = 0; i < 4; ++i) {
          if (s.angle_steps[i] < angle_min_[i] || s.angle_steps[i] > angle_max_[i]) return nack(f, p::NackReason::out_of_range);
        }
        have_applied_ = true;
        last_applied_seq_ = f.seq;
        last_valid_rx_ms_ = now_ms;
        // The targets move at the rate of the last two SETPOINTs, when they
        // came within 200 ms of each other (a stream, not a jump).
        const uint32_t gap_ms = now_ms - last_setpoint_ms_;
        const bool streaming = have_setpoint_ && gap_ms > 0 && gap_ms <= 200;
        for (int i = 0; i < 4; ++i) {
          speed_x16_[i] = s.speed_counts_x16[i];
          float rate = 0.0f;
          if (streaming) {
            rate = static_cast<float>(s.angle_steps[i] - last_setpoint_steps_[i]) * 1000.0f / static_cast<float>(gap_ms);
            if (rate > steer_rate_) rate = steer_rate_;
            if (rate < -steer_rate_) rate = -steer_rate_;
          }
          steppers_[i].follow(s.angle_steps[i], rate, streaming ? static_cast<float>(gap_ms) / 1000.0f : 0.0f, angle_min_[i],
                              angle_max_[i]);
          last_setpoint_steps_[i] = s.angle_steps[i];
          braking_[i] = false;
        }
        have_setpoint_ = true;
        last_setpoint_ms_ = now_ms;
        expiry_ = s.valid_ms != 0;
        expires_ms_ = now_ms + s.valid_ms;
        faults_ = static_cast<uint16_t>(faults_ & ~(p::kFaultWatchdog | p::kFaultExpired | p::kFaultStopped));
        return;
      }
      case p::FrameType::heartbeat:
        last_valid_rx_ms_ = now_ms;
        return;
      case p::FrameType::stop: {
        // A STOP is always carried out; one whose reason is not a known one
        // is answered NACK out_of_range so that the host learns of its bug.
        p::Stop st;
        const bool known = p::parse(f, st);
        stop_motors(p::kFaultStopped);
        // Acknowledged: the next SETPOINT drives again (an E-stop only once its input is released).
        uint16_t cleared = kLatched;
        if (estop_input_) cleared = static_cast<uint16_t>(cleared & ~p::kFaultEStop);
        faults_ = static_cast<uint16_t>(faults_ & ~cleared);
        if (!known) nack(f, p::NackReason::out_of_range);
        return;
      }
      case p::FrameType::config: {
        p::Config c;
        if (!p::parse(f, c)) return nack(f, p::NackReason::out_of_range);
        apply(c);
        send(p::to_frame(p::Ack{f.type, f.seq}, seq_++));
        return;
      }
      case p::FrameType::telemetry:
      case p::FrameType::ack:
      case p::FrameType::nack:
      case p::FrameType::error:
        return nack(f, p::NackReason::unsupported);
    }
  }

  CoreDefaults d_;
  p::Decoder decoder_;
  Ring tx_;
  uint16_t seq_ = 0, last_rx_seq_ = 0;
  uint32_t last_valid_rx_ms_ = 0, expires_ms_ = 0, next_heartbeat_ms_ = 0, next_telemetry_ms_ = 0;
  bool expiry_ = false;
  uint16_t faults_ = p::kFaultConfig | p::kFaultNotHomed | p::kFaultWatchdog;
  uint16_t watchdog_ms_;
  // From CONFIG (nothing moves before one).
  bool configured_ = false;
  float kp_ = 0.0f, ki_ = 0.0f, kd_ = 0.0f, limit_ = 0.0f, steer_rate_ = 1.0f, steer_accel_ = 1.0f;
  int32_t angle_min_[4] = {}, angle_max_[4] = {}, home_offset_[4] = {};
  int32_t zero_shift_[4] = {};  // what the last re-base took off each axis's counter
  uint16_t brake_decel_x16_ = 1;
  uint8_t flags_ = 0;
  // Sequence: the last SETPOINT applied, and what was dropped as stale.
  bool received_ = false, have_applied_ = false, have_setpoint_ = false;
  uint32_t last_setpoint_ms_ = 0;
  int32_t last_setpoint_steps_[4] = {0, 0, 0, 0};
  uint16_t last_applied_seq_ = 0, stale_setpoints_ = 0;
  // Braking and the E-stop.
  float brake_ref_[4] = {};
  bool braking_[4] = {};
  bool estop_input_ = false, brake_ = false;
  int16_t speed_x16_[4] = {};
  float measured_counts_[4] = {};
  float duty_[4] = {};
  Pid pid_[4];
  uint16_t stall_ticks_[4] = {}, against_ticks_[4] = {};
  float last_turning_[4] = {};
  uint16_t stall_ticks_limit_, against_ticks_limit_;
  StepPlanner steppers_[4];
  HomingAxis homing_[4];
  int32_t positions_[4] = {};
  uint16_t error_counts_[6] = {};
  uint32_t frames_received_ = 0, decode_errors_ = 0;
};

}  // namespace firmware
}  // namespace rowpilot
