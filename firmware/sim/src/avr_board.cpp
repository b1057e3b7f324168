#include "rowpilot/firmware_sim/avr_board.hpp"

#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <deque>

extern "C" {
#include <avr_ioport.h>
#include <avr_uart.h>
#include <sim_avr.h>
#include <sim_elf.h>
#include <sim_irq.h>
}

#include "rowpilot/core/error.hpp"

namespace rowpilot::firmware_sim {

namespace {
// ATmega2560 data-space addresses (datasheet, register summary).
constexpr int kPortA = 0x22, kPortC = 0x28, kPortL = 0x10B;
constexpr int kOcr3a = 0x98, kOcr3b = 0x9A, kOcr3c = 0x9C, kOcr4a = 0xA8;
constexpr double kPwmTop = 799.0;
// Gray code of a quadrature encoder: A in bit 0, B in bit 1.
constexpr std::uint8_t kGray[4] = {0b00, 0b01, 0b11, 0b10};
}  // namespace

struct AvrBoard::State {
  avr_t* avr = nullptr;
  elf_firmware_t fw{};  // simavr allocates its buffers; freed with the board
  std::deque<std::uint8_t> to_avr;
  std::vector<std::uint8_t> from_avr;
  bool xon = true;
  AvrBoard* board = nullptr;
  std::uint8_t last_port_a = 0;
  avr_cycle_count_t next_byte = 0;  // when the line can carry the next byte to the AVR
  // What the models drive on the input ports: simavr keeps these as the pins'
  // "external" levels, so that the firmware's pull-up writes do not override them.
  std::uint8_t port_b = 0x00, port_l = 0xFF;

  void drive(char port, int pin, bool high) {
    std::uint8_t& levels = port == 'B' ? port_b : port_l;
    const auto bit = static_cast<std::uint8_t>(1u << pin);
    levels = static_cast<std::uint8_t>(high ? (levels | bit) : (levels & ~bit));
    avr_ioport_external_t e{};
    e.name = static_cast<unsigned char>(port) & 0x7F;
    e.mask = port == 'B' ? 0xFF : (0x80 | 0x40 | 0x0F);  // port L: the jumper, the E-stop and the four switches
    e.value = levels;
    const bool b = port == 'B';
    avr_ioctl(avr, b ? AVR_IOCTL_IOPORT_SET_EXTERNAL('B') : AVR_IOCTL_IOPORT_SET_EXTERNAL('L'), &e);
    avr_raise_irq(avr_io_getirq(avr, b ? AVR_IOCTL_IOPORT_GETIRQ('B') : AVR_IOCTL_IOPORT_GETIRQ('L'), pin), high ? 1 : 0);
  }
};

namespace {

void on_uart_out(avr_irq_t*, std::uint32_t value, void* param) {
  static_cast<AvrBoard::State*>(param)->from_avr.push_back(static_cast<std::uint8_t>(value));
}
void on_xon(avr_irq_t*, std::uint32_t, void* param) { static_cast<AvrBoard::State*>(param)->xon = true; }
void on_xoff(avr_irq_t*, std::uint32_t, void* param) { static_cast<AvrBoard::State*>(param)->xon = false; }

// simavr's messages: errors to stderr; its progress notes ("Loaded 11006
// .text ...") would land in the output of every program that runs a board.
void errors_only(avr_t*, const int level, const char* format, va_list ap) {
  if (level <= LOG_ERROR) std::vfprintf(stderr, format, ap);
}

}  // namespace

AvrBoard::AvrBoard(const std::string& elf_path, const VehicleProfile& profile, const AvrBoardOptions& options)
    : s_(std::make_unique<State>()), p_(profile), options_(options) {
  avr_global_logger_set(errors_only);
  elf_firmware_t& fw = s_->fw;
  if (elf_read_firmware(elf_path.c_str(), &fw) != 0) throw Error(ErrorKind::bad_input, elf_path + ": cannot read the firmware ELF");
  s_->avr = avr_make_mcu_by_name("atmega2560");
  if (s_->avr == nullptr) throw Error(ErrorKind::bad_input, "simavr does not know the atmega2560");
  avr_init(s_->avr);
  s_->avr->frequency = 16000000;
  avr_load_firmware(s_->avr, &fw);
  s_->board = this;
  // UART0: no console echo; bytes out to us, flow control from its input FIFO.
  std::uint32_t flags = 0;
  avr_ioctl(s_->avr, AVR_IOCTL_UART_GET_FLAGS('0'), &flags);
  flags &= ~static_cast<std::uint32_t>(AVR_UART_FLAG_STDIO);
  avr_ioctl(s_->avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
  avr_irq_register_notify(avr_io_getirq(s_->avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT), on_uart_out, s_.get());
  avr_irq_register_notify(avr_io_getirq(s_->avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XON), on_xon, s_.get());
  avr_irq_register_notify(avr_io_getirq(s_->avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XOFF), on_xoff, s_.get());
  // Encoders idle at state 0 on both lines.
  for (int pin = 0; pin < 8; ++pin) s_->drive('B', pin, false);
  // The homing jumper and the home switches (all to ground when closed).
  s_->drive('L', 7, !options_.homing_jumper);
  s_->drive('L', 6, true);  // the E-stop released
  update_home_switches(true);
}

void AvrBoard::set_estop(bool pressed) { s_->drive('L', 6, !pressed); }

bool AvrBoard::brake() const noexcept { return (s_->avr->data[kPortL] & 0x20) != 0; }

void AvrBoard::update_home_switches(bool force) {
  for (std::size_t i = 0; i < 4; ++i) {
    const auto bit = static_cast<std::uint8_t>(1u << i);
    const bool closed = steps_[i] <= -options_.home_offset_steps[i];
    if (!force && ((home_closed_ & bit) != 0) == closed) continue;
    home_closed_ = static_cast<std::uint8_t>(closed ? (home_closed_ | bit) : (home_closed_ & ~bit));
    s_->drive('L', static_cast<int>(i), !closed);
  }
}

AvrBoard::~AvrBoard() {
  if (s_->avr != nullptr) {
    avr_terminate(s_->avr);
    std::free(s_->avr);  // avr_core_allocate's malloc; avr_terminate frees only what it points to
  }
  // What elf_read_firmware allocated (the core may point into the symbols until terminated).
  elf_firmware_t& fw = s_->fw;
  std::free(fw.flash);
  std::free(fw.eeprom);
  std::free(fw.fuse);
  std::free(fw.lockbits);
  for (std::uint32_t i = 0; i < fw.symbolcount; ++i) std::free(fw.symbol[i]);
  std::free(fw.symbol);
}

void AvrBoard::write_uart(const std::uint8_t* data, std::size_t n) { s_->to_avr.insert(s_->to_avr.end(), data, data + n); }

std::vector<std::uint8_t> AvrBoard::take_uart_output() {
  std::vector<std::uint8_t> out;
  out.swap(s_->from_avr);
  return out;
}

double AvrBoard::time_s() const noexcept { return static_cast<double>(s_->avr->cycle) / 16e6; }

double AvrBoard::duty(int wheel) const noexcept {
  const std::uint8_t* d = s_->avr->data;
  const int at[4] = {kOcr3a, kOcr3b, kOcr3c, kOcr4a};
  const double ocr = d[at[wheel]] | (d[at[wheel] + 1] << 8);
  const bool reverse = (d[kPortC] >> wheel) & 1;
  return (reverse ? -1.0 : 1.0) * ocr / kPwmTop;
}

void AvrBoard::run_for(double seconds) {
  avr_t* avr = s_->avr;
  // The models' step: 2 us (32 AVR cycles), so that encoder edges arrive one
  // at a time, as they do from a real encoder, and not in bursts. The last
  // instruction runs past a step's end: each step lasts the cycles it took
  // (counting a fixed 2 us ran the motors 1.6 % slow against the AVR's clock).
  const auto cycles_per_step = static_cast<avr_cycle_count_t>(2e-6 * 16e6);
  const double counts_per_m = p_.encoder.ppr * p_.encoder.quadrature * p_.encoder.gear_ratio / (2.0 * M_PI * p_.geometry.wheel_radius_m);
  // One UART byte per 10 bits at 115200 baud.
  const auto cycles_per_byte = static_cast<avr_cycle_count_t>(16e6 * 10.0 / 115200.0);
  avr_cycle_count_t& next_byte = s_->next_byte;
  const avr_cycle_count_t end = avr->cycle + static_cast<avr_cycle_count_t>(seconds * 16e6);
  while (avr->cycle < end) {
    const avr_cycle_count_t step_start = avr->cycle;
    const avr_cycle_count_t step_end = step_start + cycles_per_step;
    while (avr->cycle < step_end) {
      const int state = avr_run(avr);
      if (state == cpu_Done || state == cpu_Crashed)
        throw Error(ErrorKind::link, "the simulated firmware stopped (simavr state " + std::to_string(state) + ")");
      // STEP edges: count on the rising edge, signed by DIR.
      const std::uint8_t a = avr->data[kPortA];
      const std::uint8_t rising = static_cast<std::uint8_t>(a & ~s_->last_port_a);
      if (rising != 0) {
        for (int i = 0; i < 4; ++i) {
          if ((rising >> (2 * i)) & 1) steps_[static_cast<std::size_t>(i)] += ((a >> (2 * i + 1)) & 1) ? 1 : -1;
        }
        update_home_switches(false);
      }
      s_->last_port_a = a;
    }
    if (!s_->to_avr.empty() && s_->xon && avr->cycle >= next_byte) {
      avr_raise_irq(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT), s_->to_avr.front());
      s_->to_avr.pop_front();
      next_byte = avr->cycle + cycles_per_byte;
    }
    // Motors and encoders.
    const double dt = static_cast<double>(avr->cycle - step_start) / 16e6;
    const double alpha = dt / p_.drive.motor_time_constant_s;  // first order, dt << tau
    for (int i = 0; i < 4; ++i) {
      const std::size_t k = static_cast<std::size_t>(i);
      speed_[k] = blocked_[k] ? 0.0 : speed_[k] + (duty(i) * p_.drive.max_speed_mps - speed_[k]) * alpha;
      turn_counts_[k] += speed_[k] * dt * counts_per_m;
      const auto target = static_cast<std::int64_t>(std::floor(turn_counts_[k]));
      while (edges_[k] != target) {
        edges_[k] += target > edges_[k] ? 1 : -1;
        // One line changes per count (Gray code): raise only that one.
        const std::uint8_t g = kGray[static_cast<std::size_t>(((edges_[k] % 4) + 4) % 4)];
        const std::uint8_t changed = static_cast<std::uint8_t>(g ^ lines_[k]);
        lines_[k] = g;
        if (changed & 1) s_->drive('B', 2 * i, (g & 1) != 0);
        if (changed & 2) s_->drive('B', 2 * i + 1, ((g >> 1) & 1) != 0);
      }
    }
  }
}

}  // namespace rowpilot::firmware_sim
