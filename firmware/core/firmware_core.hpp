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
// the main loop (1 kHz): from the axis's position it sets the speed, braking
// in time to stop at the target (v^2 <= 2 a d). The pulses themselves come
// from a fixed-rate timer ISR as a phase accumulator (phase_increment), which
// needs no floating point. At the target the axis stops at once from the
// braking speed there (sqrt(2 a) steps/s for the last step: 220 steps/s at
// 24,000 steps/s^2), well under a stepper's start-stop speed.
class StepPlanner {
 public:
  float plan(int32_t position, float dt, float max_rate, float max_accel) {
    const int32_t to_go = target_ - position;
    if (to_go == 0 && velocity_ == 0.0f) return 0.0f;  // idle: no floating point
    const float dist = static_cast<float>(to_go < 0 ? -to_go : to_go);
    const float dir = to_go > 0 ? 1.0f : (to_go < 0 ? -1.0f : 0.0f);
    float v_allowed = max_rate;
    const float v_brake = __builtin_sqrtf(2.0f * max_accel * dist);
    if (v_brake < v_allowed) v_allowed = v_brake;
    const float v_goal = dir * v_allowed;
    const float dv = max_accel * dt;
    if (velocity_ < v_goal) velocity_ = velocity_ + dv > v_goal ? v_goal : velocity_ + dv;
    if (velocity_ > v_goal) velocity_ = velocity_ - dv < v_goal ? v_goal : velocity_ - dv;
    if (to_go == 0) velocity_ = 0.0f;
    return velocity_;
  }
  void set_target(int32_t t) { target_ = t; }
  int32_t target() const { return target_; }
  float velocity() const { return velocity_; }

 private:
  int32_t target_ = 0;
  float velocity_ = 0.0f;
};

// Q16 steps per ISR tick for a speed in steps/s.
inline int32_t phase_increment(float steps_per_s, float isr_hz) {
  return static_cast<int32_t>(steps_per_s / isr_hz * 65536.0f);
}

struct CoreDefaults {
  uint16_t watchdog_ms = 200;
  float kp = 139.0f / 65536.0f;  // the prototype's CONFIG (docs/protocol.md), until one arrives
  float ki = 836.0f / 65536.0f;
  float kd = 0.0f;
  float output_limit = 1.0f;
  float steer_rate_steps_s = 6000.0f;
  float steer_accel_steps_s2 = 24000.0f;
  uint16_t telemetry_period_ms = 20;
  uint16_t heartbeat_period_ms = 1000;
  float tick_hz = 100.0f;
};

class Core {
 public:
  explicit Core(const CoreDefaults& d = CoreDefaults{})
      : d_(d), watchdog_ms_(d.watchdog_ms), kp_(d.kp), ki_(d.ki), kd_(d.kd), limit_(d.output_limit),
        steer_rate_(d.steer_rate_steps_s), steer_accel_(d.steer_accel_steps_s2) {}

  // One byte from the UART at now_ms.
  void receive(uint8_t byte, uint32_t now_ms) {
    const p::DecodeStatus s = decoder_.feed(byte);
    switch (s) {
      case p::DecodeStatus::incomplete:
      case p::DecodeStatus::empty: return;
      case p::DecodeStatus::frame: handle(decoder_.frame(), now_ms); return;
      default: {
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
      next_heartbeat_ms_ = now_ms + d_.heartbeat_period_ms;
    }
    if (static_cast<int32_t>(now_ms - next_telemetry_ms_) >= 0) {
      p::Telemetry t;
      for (int i = 0; i < 4; ++i) {
        t.speed_counts_x16[i] = static_cast<int16_t>(measured_counts_[i] * 16);
        t.angle_steps[i] = static_cast<int16_t>(positions_[i]);
      }
      t.faults = faults_;
      t.last_seq = last_rx_seq_;
      t.time_ms = now_ms;
      send(p::to_frame(t, seq_++));
      next_telemetry_ms_ = now_ms + d_.telemetry_period_ms;
    }
  }

  // The 100 Hz control tick: counts measured over the last tick in, duties out.
  void control_tick(const int16_t counts_this_tick[4]) {
    const float dt = 1.0f / d_.tick_hz;
    for (int i = 0; i < 4; ++i) {
      measured_counts_[i] = counts_this_tick[i];
      if (stopped()) {
        pid_[i].reset();
        duty_[i] = 0.0f;
        continue;
      }
      // Error in counts per tick: the setpoint's x16 fixed point over 16.
      const float error = static_cast<float>(speed_x16_[i]) / 16.0f - static_cast<float>(counts_this_tick[i]);
      duty_[i] = pid_[i].step(error, dt, kp_, ki_, kd_, limit_);
    }
  }

  // The steering axes' speeds for the next dt from their positions (the
  // step ISR's counters): phase increments for an ISR at isr_hz.
  void plan_steppers(const int32_t positions[4], float dt, float isr_hz, int32_t increments[4]) {
    for (int i = 0; i < 4; ++i) {
      positions_[i] = positions[i];
      const float v = steppers_[i].plan(positions[i], dt, steer_rate_, steer_accel_);
      increments[i] = v == 0.0f ? 0 : phase_increment(v, isr_hz);
    }
  }
  int32_t steer_target(int i) const { return steppers_[i].target(); }

  bool take_output(uint8_t& b) { return tx_.pop(b); }
  bool has_output() const { return !tx_.empty(); }
  float duty(int i) const { return duty_[i]; }
  uint16_t faults() const { return faults_; }
  void set_fault(uint16_t bit, bool on) { faults_ = static_cast<uint16_t>(on ? (faults_ | bit) : (faults_ & ~bit)); }
  int16_t speed_setpoint_x16(int i) const { return speed_x16_[i]; }
  uint16_t watchdog_ms() const { return watchdog_ms_; }
  bool stopped() const { return (faults_ & (p::kFaultWatchdog | p::kFaultExpired | p::kFaultStopped)) != 0; }

 private:
  void send(const p::Frame& f) {
    uint8_t wire[p::kMaxEncoded];
    const size_t n = p::encode(f, wire, sizeof wire);
    for (size_t i = 0; i < n; ++i) tx_.push(wire[i]);
  }
  void stop_motors(uint16_t bit) {
    for (int i = 0; i < 4; ++i) speed_x16_[i] = 0;
    faults_ = static_cast<uint16_t>(faults_ | bit);
    expiry_ = false;
  }
  void handle(const p::Frame& f, uint32_t now_ms) {
    last_rx_seq_ = f.seq;
    switch (f.type) {
      case p::FrameType::setpoint: {
        p::Setpoint s;
        if (!p::parse(f, s)) {
          send(p::to_frame(p::Nack{f.type, f.seq, p::NackReason::out_of_range}, seq_++));
          return;
        }
        last_valid_rx_ms_ = now_ms;
        for (int i = 0; i < 4; ++i) {
          speed_x16_[i] = s.speed_counts_x16[i];
          steppers_[i].set_target(s.angle_steps[i]);
        }
        expiry_ = s.valid_ms != 0;
        expires_ms_ = now_ms + s.valid_ms;
        faults_ = static_cast<uint16_t>(faults_ & ~(p::kFaultWatchdog | p::kFaultExpired | p::kFaultStopped));
        return;
      }
      case p::FrameType::heartbeat: last_valid_rx_ms_ = now_ms; return;
      case p::FrameType::stop: stop_motors(p::kFaultStopped); return;
      case p::FrameType::config: {
        p::Config c;
        if (!p::parse(f, c)) {
          send(p::to_frame(p::Nack{f.type, f.seq, p::NackReason::out_of_range}, seq_++));
          return;
        }
        kp_ = static_cast<float>(c.kp_q16) / 65536.0f;
        ki_ = static_cast<float>(c.ki_q16) / 65536.0f;
        kd_ = static_cast<float>(c.kd_q16) / 65536.0f;
        limit_ = static_cast<float>(c.output_limit_pct) / 100.0f;
        watchdog_ms_ = c.watchdog_ms;
        if (c.steer_rate_steps_s > 0) steer_rate_ = c.steer_rate_steps_s;
        if (c.steer_accel_steps_s2 > 0) steer_accel_ = c.steer_accel_steps_s2;
        faults_ = static_cast<uint16_t>(faults_ & ~p::kFaultConfig);
        send(p::to_frame(p::Ack{f.type, f.seq}, seq_++));
        return;
      }
      case p::FrameType::telemetry:
      case p::FrameType::ack:
      case p::FrameType::nack:
      case p::FrameType::error: send(p::to_frame(p::Nack{f.type, f.seq, p::NackReason::unsupported}, seq_++)); return;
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
  float kp_, ki_, kd_, limit_, steer_rate_, steer_accel_;
  int16_t speed_x16_[4] = {};
  int16_t measured_counts_[4] = {};
  float duty_[4] = {};
  Pid pid_[4];
  StepPlanner steppers_[4];
  int32_t positions_[4] = {};
  uint16_t error_counts_[6] = {};
};

}  // namespace firmware
}  // namespace rowpilot
