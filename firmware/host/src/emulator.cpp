#include "rowpilot/firmware/emulator.hpp"

#include <cmath>

#include "firmware_core.hpp"
#include "rowpilot/link/wire_units.hpp"
#include "rowpilot/vehicle_model/firmware_units.hpp"

namespace rowpilot::firmware {

namespace {

namespace fw = rowpilot::firmware;

// What the firmware knows before any CONFIG.
fw::CoreDefaults defaults_of(const EmulatorOptions& o) {
  fw::CoreDefaults d;
  d.watchdog_ms = o.watchdog_ms;
  d.home_switches = o.home_switch_steps.has_value();
  d.telemetry_period_ms = static_cast<std::uint16_t>(std::lround(1000.0 / o.telemetry_hz));
  d.heartbeat_period_ms = static_cast<std::uint16_t>(o.heartbeat_period_ms);
  d.tick_hz = static_cast<float>(link::protocol::kControlTickHz);  // wire_units checks the profile says the same
  return d;
}

constexpr double kTimerUs = 4.0;     // Timer5: 4 us per count
constexpr int kPlanMs = 4;           // step planning at 250 Hz, as on the Mega
constexpr double kBrakeTauS = 0.03;  // a driver's brake input: the wheel stops within about 0.1 s

}  // namespace

// One wheel's encoder as the firmware's pin-change ISR sees it: positions in
// A edges (2x decoding), edges crossed within each 1 ms step at the times a
// constant speed over the step puts them, rising A edges timed while the
// firmware's EdgeSpeed asks for it.
struct Encoder {
  double position = 0.0;  // A edges, real-valued
  fw::EdgeWindow window;
  fw::EdgeSpeed speed;

  void move(double edges_per_s, double t0_us) {
    const double from = position, to = position + edges_per_s * 1e-3;
    position = to;
    if (from == to) return;
    const bool forward = to > from;
    // The integers crossed, in the order they are crossed.
    auto k = static_cast<long long>(forward ? std::floor(from) + 1 : std::ceil(from) - 1);
    for (; forward ? static_cast<double>(k) <= to : static_cast<double>(k) >= to; k += forward ? 1 : -1) {
      window.edges = static_cast<std::int16_t>(window.edges + (forward ? 1 : -1));
      // A is high at odd positions: a rising edge lands on one going forward, leaves an even one backward.
      const long long state = forward ? k : k - 1;
      if (speed.timing() && (state & 1) != 0) {
        const double t_us = t0_us + (static_cast<double>(k) - from) / (to - from) * 1000.0;
        window.stamped = true;
        window.stamp = static_cast<std::uint16_t>(static_cast<long long>(t_us / kTimerUs) & 0xFFFF);
        window.edges_at_stamp = window.edges;
      }
    }
  }
  // The control tick's boundary: the firmware's estimate in A edges per tick.
  float tick(double t_us) {
    window.end = static_cast<std::uint16_t>(static_cast<long long>(t_us / kTimerUs) & 0xFFFF);
    const float est = speed.update(window, static_cast<float>(10000.0 / kTimerUs));
    window = fw::EdgeWindow{};
    return est;
  }
};

struct FirmwareEmulator::State {
  State(const VehicleProfile& p, const EmulatorOptions& o)
      : core(defaults_of(o)),
        home_switch_steps(o.home_switch_steps),
        estop_at_ms(o.estop_at_ms),
        units(link::wire_units(p)),
        max_speed_mps(p.drive.max_speed_mps),
        tau_s(p.drive.motor_time_constant_s),
        tick_ms(link::protocol::kControlTickMs) {}

  fw::Core core;
  std::optional<std::array<std::int32_t, 4>> home_switch_steps;
  std::optional<std::uint32_t> estop_at_ms;
  std::array<std::int32_t, 4> power_up{};  // each axis's counter position at power-up, moved by homing's zeroing
  FirmwareUnits units;
  double max_speed_mps, tau_s;
  int tick_ms;
  std::uint32_t now_ms = 0, boot_ms = 0;
  std::array<double, 4> speed_mps{};
  std::array<Encoder, 4> encoders{};
  std::array<std::int32_t, 4> steps{}, step_inc{};
  std::array<std::int32_t, 4> step_acc{};
  bool estop = false;
  std::vector<std::uint8_t> out;

  std::uint32_t since_boot() const { return now_ms - boot_ms; }

  void drain() {
    std::uint8_t b;
    while (core.take_output(b)) out.push_back(b);
  }

  // One millisecond of the firmware's main loop and of the actuators.
  void step() {
    ++now_ms;
    const std::uint32_t t = since_boot();
    if (estop_at_ms && t >= *estop_at_ms) estop = true;
    const double t0_us = (static_cast<double>(t) - 1.0) * 1000.0;
    // A braked wheel stops on the driver's brake, faster than the motor's own response.
    const double alpha = 1.0 - std::exp(-1e-3 / (core.brake() ? kBrakeTauS : tau_s));
    const double a_edges_per_m = units.speed_to_counts_per_tick(1.0) * units.tick_hz() / 2.0;  // 2x of the 4x counts
    for (std::size_t i = 0; i < 4; ++i) {
      speed_mps[i] += (static_cast<double>(core.duty(static_cast<int>(i))) * max_speed_mps - speed_mps[i]) * alpha;
      encoders[i].move(speed_mps[i] * a_edges_per_m, t0_us);
      // The step ISR at 1 kHz here: Q16 steps per millisecond, stopping at the target.
      const std::int32_t target = core.steer_target(static_cast<int>(i));
      step_acc[i] += step_inc[i];
      while (step_acc[i] >= 65536 && steps[i] != target) step_acc[i] -= 65536, ++steps[i];
      while (step_acc[i] <= -65536 && steps[i] != target) step_acc[i] += 65536, --steps[i];
      if (steps[i] == target) step_acc[i] = 0;
    }
    core.poll(t);
    if (t % kPlanMs == 0) {
      std::int32_t inc[4];
      std::uint8_t closed = 0;
      for (std::size_t i = 0; i < 4 && home_switch_steps; ++i) {
        if (steps[i] - power_up[i] <= -(*home_switch_steps)[i]) closed = static_cast<std::uint8_t>(closed | (1u << i));
      }
      const std::uint8_t zeroed = core.plan_steppers(steps.data(), closed, static_cast<float>(kPlanMs) * 1e-3f, 1000.0f, inc);
      for (std::size_t i = 0; i < 4; ++i) {
        step_inc[i] = inc[i];
        // No step since the counter was read (the ISR here runs in step()): zero it.
        if ((zeroed & (1u << i)) != 0) {
          const std::int32_t shift = core.zero_shift(static_cast<int>(i));
          power_up[i] -= shift, steps[i] -= shift;
        }
      }
    }
    if (static_cast<int>(t % static_cast<std::uint32_t>(tick_ms)) == 0) {
      float counts[4];
      for (std::size_t i = 0; i < 4; ++i) counts[i] = 2.0f * encoders[i].tick(static_cast<double>(t) * 1000.0);
      core.set_estop(estop, steps.data());
      core.control_tick(counts);
    }
    drain();
  }
};

FirmwareEmulator::FirmwareEmulator(const VehicleProfile& p, const EmulatorOptions& o, std::uint32_t now_ms)
    : s_(std::make_unique<State>(p, o)) {
  s_->now_ms = s_->boot_ms = now_ms;
  s_->core.poll(0);  // the boot HEARTBEAT
  s_->drain();
}

FirmwareEmulator::~FirmwareEmulator() = default;
FirmwareEmulator::FirmwareEmulator(FirmwareEmulator&&) noexcept = default;
FirmwareEmulator& FirmwareEmulator::operator=(FirmwareEmulator&&) noexcept = default;

void FirmwareEmulator::receive(const std::uint8_t* data, std::size_t n, std::uint32_t now_ms) {
  advance(now_ms);
  for (std::size_t i = 0; i < n; ++i) s_->core.receive(data[i], s_->since_boot());
  s_->drain();
}

void FirmwareEmulator::advance(std::uint32_t now_ms) {
  while (static_cast<std::int32_t>(now_ms - s_->now_ms) > 0) s_->step();
}

std::vector<std::uint8_t> FirmwareEmulator::take_output() {
  std::vector<std::uint8_t> o;
  o.swap(s_->out);
  return o;
}

std::array<double, 4> FirmwareEmulator::wheel_speed_counts_x16() const noexcept {
  std::array<double, 4> out{};
  for (std::size_t i = 0; i < 4; ++i) out[i] = s_->units.speed_to_counts_per_tick(s_->speed_mps[i]) * 16.0;
  return out;
}

std::array<double, 4> FirmwareEmulator::steering_steps() const noexcept {
  std::array<double, 4> out{};
  for (std::size_t i = 0; i < 4; ++i) out[i] = static_cast<double>(s_->steps[i]);
  return out;
}

std::uint16_t FirmwareEmulator::faults() const noexcept { return s_->core.faults(); }
void FirmwareEmulator::set_estop(bool pressed) noexcept { s_->estop = pressed; }
bool FirmwareEmulator::brake() const noexcept { return s_->core.brake(); }
std::uint16_t FirmwareEmulator::watchdog_ms() const noexcept { return s_->core.watchdog_ms(); }
std::uint32_t FirmwareEmulator::frames_received() const noexcept { return s_->core.frames_received(); }
std::uint32_t FirmwareEmulator::decode_errors() const noexcept { return s_->core.decode_errors(); }

}  // namespace rowpilot::firmware
