// Streams a planned trajectory's wheel setpoints to the firmware over a
// serial port: a real Mega (stream_plan PLAN.json VEHICLE.yaml /dev/ttyACM0),
// or, with --emulate, the firmware's own core served on a pseudo-terminal in
// this process. With SECONDS it stops (STOP sent) after that long.
//   stream_plan PLAN.json VEHICLE.yaml PORT|--emulate [SECONDS]

#include <atomic>
#include <chrono>
#include <iostream>
#include <optional>
#include <string>
#include <thread>

#include "rowpilot/core/error.hpp"
#include "rowpilot/firmware/emulator.hpp"
#include "rowpilot/link/serial_port.hpp"
#include "rowpilot/link/streamer.hpp"
#include "rowpilot/link/wire_units.hpp"
#include "rowpilot/pipeline/stream_schedule.hpp"
#include "rowpilot/planner/trajectory_io.hpp"
#include "rowpilot/tracker/setpoints.hpp"
#include "rowpilot/vehicle_model/profile_yaml.hpp"

int main(int argc, char** argv) {
  if (argc != 4 && argc != 5) {
    std::cerr << "usage: stream_plan PLAN.json VEHICLE.yaml PORT|--emulate [SECONDS]\n";
    return 2;
  }
  try {
    const std::string plan_path = argv[1];
    const rowpilot::planner::Trajectory plan = rowpilot::planner::load_trajectory(plan_path);
    const rowpilot::VehicleProfile vehicle = rowpilot::load_vehicle_profile(argv[2]);
    rowpilot::link::ReplaySource source(
        rowpilot::pipeline::wire_schedule(rowpilot::tracker::trajectory_setpoints(plan, vehicle, plan_path), vehicle, plan_path));

    std::atomic<bool> stop{false}, emulator_stop{false};
    std::optional<rowpilot::link::PseudoTerminal> pty;
    std::optional<rowpilot::firmware::FirmwareEmulator> emulator;
    std::thread firmware;
    std::string port = argv[3];
    if (port == "--emulate") {
      pty.emplace(rowpilot::link::PseudoTerminal::open());
      emulator.emplace(vehicle, rowpilot::firmware::EmulatorOptions{}, 0);
      firmware = std::thread([&] { rowpilot::firmware::serve(*emulator, *pty, std::chrono::steady_clock::now(), emulator_stop); });
      port = pty->slave_path();
    }
    std::thread timer;
    if (argc == 5) {
      const double seconds = std::stod(argv[4]);
      timer = std::thread([&stop, seconds] {
        std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
        stop = true;
      });
    }
    rowpilot::link::StreamOptions options;
    options.config = rowpilot::link::to_wire_config(vehicle, 200);
    rowpilot::link::StreamObserver telemetry;  // a real program logs what comes back (see link/stream_log.hpp)
    const rowpilot::link::StreamResult r = rowpilot::link::stream_setpoints(port, source, options, telemetry, stop);
    stop = true;
    emulator_stop = true;
    if (timer.joinable()) timer.join();
    if (firmware.joinable()) firmware.join();
    std::cout << "streamed " << r.stats.setpoints_sent << " setpoints to " << port << ", " << r.stats.telemetry_received
              << " telemetry frames back: " << rowpilot::link::to_string(r.end) << (r.message.empty() ? "" : ": " + r.message) << "\n";
    const bool ok = r.end == rowpilot::link::StreamEnd::end_of_plan || r.end == rowpilot::link::StreamEnd::user_stop;
    return ok ? 0 : 4;
  } catch (const rowpilot::Error& e) {
    std::cerr << "stream_plan: " << e.what() << "\n";
    return rowpilot::exit_code(e.kind());
  }
}
