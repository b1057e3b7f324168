// rowpilot firmware for the Arduino Mega 2560 (ATmega2560, 16 MHz),
// register-level, no Arduino core. The protocol, watchdog, PID loops and
// step planning are firmware/core/ (host-tested); this file is the hardware:
//   Timer0  1 kHz system tick (milliseconds, 100 Hz control tick, step planning)
//   Timer1  10 kHz step pulses (phase accumulators)
//   Timer3/4 20 kHz PWM to the four motor drivers
//   PCINT2  quadrature decoding of the four encoders on port K
//   USART0  115200 8N1, interrupt-driven ring buffers
// Encoder edge budget: one PCINT interrupt handles every edge on port K in
// about 70 cycles with its entry and exit, so the chip serves some 200,000
// edges/s at most and the design keeps under half of that: 25,000 edges/s
// per wheel, which is 2.1 m/s at 4800 counts per turn of a 0.065 m wheel
// (4x decoding). The robot's counter-phase limit is 2.8 m/s: faster
// than 2.1 m/s, set the encoders' gear to 1:1 or decode 2x (docs/firmware.md).

#include <avr/interrupt.h>
#include <avr/io.h>
#include <util/atomic.h>

#include "firmware_core.hpp"
#include "pins.hpp"

namespace {

using rowpilot::firmware::Core;
using rowpilot::firmware::Ring;

Core core;
Ring rx;

volatile uint32_t g_ms = 0;
volatile bool g_tick = false;  // 100 Hz control tick due
volatile bool g_plan = false;  // 1 kHz step planning due

// Encoders.
volatile int32_t g_counts[4] = {};
volatile uint8_t g_last_k = 0;
// -1, 0, +1 for each (previous AB, current AB) pair: the quadrature table.
const int8_t kQuad[16] = {0, 1, -1, 0, -1, 0, 0, 1, 1, 0, 0, -1, 0, -1, 1, 0};

// Steppers: position, target and the phase accumulator driven by the 10 kHz ISR.
volatile int32_t g_step_pos[4] = {};
volatile int32_t g_step_target[4] = {};
volatile int32_t g_step_inc[4] = {};
int32_t g_step_acc[4] = {};

uint32_t millis() {
  uint32_t m;
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { m = g_ms; }
  return m;
}

void uart_init() {
  UCSR0A = _BV(U2X0);
  UBRR0 = 16;  // 115200 baud at 16 MHz with U2X (2.1 % error, what the Mega's bootloader uses)
  UCSR0B = _BV(RXEN0) | _BV(TXEN0) | _BV(RXCIE0);
  UCSR0C = _BV(UCSZ01) | _BV(UCSZ00);  // 8N1
}

void timers_init() {
  // Timer0: CTC, /64, 250 counts = 1 ms.
  TCCR0A = _BV(WGM01);
  TCCR0B = _BV(CS01) | _BV(CS00);
  OCR0A = 249;
  TIMSK0 = _BV(OCIE0A);
  // Timer1: CTC, /8, 200 counts = 100 us.
  TCCR1A = 0;
  TCCR1B = _BV(WGM12) | _BV(CS11);
  OCR1A = 199;
  TIMSK1 = _BV(OCIE1A);
  // Timer3 (OC3A/B/C) and Timer4 (OC4A): fast PWM mode 14, TOP = ICRn, no prescaler.
  TCCR3A = _BV(COM3A1) | _BV(COM3B1) | _BV(COM3C1) | _BV(WGM31);
  TCCR3B = _BV(WGM33) | _BV(WGM32) | _BV(CS30);
  ICR3 = pins::kPwmTop;
  TCCR4A = _BV(COM4A1) | _BV(WGM41);
  TCCR4B = _BV(WGM43) | _BV(WGM42) | _BV(CS40);
  ICR4 = pins::kPwmTop;
  OCR3A = OCR3B = OCR3C = OCR4A = 0;
}

void io_init() {
  DDRE |= _BV(PE3) | _BV(PE4) | _BV(PE5);
  DDRH |= _BV(PH3);
  DDRC |= pins::kMotorDirMask;
  DDRA = 0xFF;  // STEP and DIR
  DDRK = 0x00;
  PORTK = 0xFF;  // encoder inputs with pull-ups
  DDRL &= static_cast<uint8_t>(~pins::kHomeMask);
  PORTL |= pins::kHomeMask;  // home switches with pull-ups
  g_last_k = PINK;
  PCMSK2 = 0xFF;
  PCICR = _BV(PCIE2);
}

void set_motor(int i, float duty) {
  const bool reverse = duty < 0.0f;
  const float mag = reverse ? -duty : duty;
  const uint16_t ocr = static_cast<uint16_t>((mag > 1.0f ? 1.0f : mag) * pins::kPwmTop);
  if (reverse) PORTC |= static_cast<uint8_t>(1u << i);
  else PORTC &= static_cast<uint8_t>(~(1u << i));
  switch (i) {
    case 0: OCR3A = ocr; break;
    case 1: OCR3B = ocr; break;
    case 2: OCR3C = ocr; break;
    default: OCR4A = ocr; break;
  }
}

// Homing: every axis steps toward negative until its switch closes, at a
// slow 500 steps/s, for at most one wheel-module turn; then that is step 0.
// Without switches (or if one never closes) the position at power-up is
// step 0 and TELEMETRY keeps the "not homed" fault.
void home() {
  const uint32_t max_steps = 200UL * 8UL * 15UL;  // one turn of the module through 1:15 at 1/8 microstepping
  uint8_t homed = 0;
  PORTA &= static_cast<uint8_t>(~(_BV(1) | _BV(3) | _BV(5) | _BV(7)));  // DIR low: negative
  for (uint32_t n = 0; n < max_steps && homed != 0x0F; ++n) {
    homed |= static_cast<uint8_t>(~PINL & pins::kHomeMask);
    uint8_t pulse = 0;
    for (int i = 0; i < 4; ++i) {
      if ((homed & (1u << i)) == 0) pulse |= static_cast<uint8_t>(1u << pins::kStepBit[i]);
    }
    PORTA |= pulse;
    __builtin_avr_delay_cycles(80);  // 5 us STEP pulse
    PORTA &= static_cast<uint8_t>(~pulse);
    __builtin_avr_delay_cycles(32000 - 80);  // 2 ms: 500 steps/s
    // Stop trying early when nothing is wired: the inputs float high.
    if (n == 2000 && homed == 0) break;
  }
  core.set_fault(rowpilot::link::protocol::kFaultNotHomed, homed != 0x0F);
}

}  // namespace

ISR(TIMER0_COMPA_vect) {
  ++g_ms;
  g_plan = true;
  if (g_ms % 10 == 0) g_tick = true;
}

ISR(TIMER1_COMPA_vect) {
  uint8_t pulse = 0, dir_set = 0, dir_clear = 0;
  for (int i = 0; i < 4; ++i) {
    if (g_step_pos[i] == g_step_target[i]) continue;
    g_step_acc[i] += g_step_inc[i];
    if (g_step_acc[i] >= 65536L) {
      g_step_acc[i] -= 65536L;
      ++g_step_pos[i];
      pulse |= static_cast<uint8_t>(1u << pins::kStepBit[i]);
      dir_set |= static_cast<uint8_t>(1u << pins::kDirBit[i]);
    } else if (g_step_acc[i] <= -65536L) {
      g_step_acc[i] += 65536L;
      --g_step_pos[i];
      pulse |= static_cast<uint8_t>(1u << pins::kStepBit[i]);
      dir_clear |= static_cast<uint8_t>(1u << pins::kDirBit[i]);
    }
  }
  if (pulse != 0) {
    PORTA = static_cast<uint8_t>((PORTA | dir_set) & ~dir_clear);
    __builtin_avr_delay_cycles(16);  // DIR setup time before STEP
    PORTA |= pulse;
    __builtin_avr_delay_cycles(48);  // STEP high for 3 us
    PORTA &= static_cast<uint8_t>(~pulse);
  }
}

ISR(PCINT2_vect) {
  const uint8_t now = PINK;
  const uint8_t before = g_last_k;
  g_last_k = now;
  for (int i = 0; i < 4; ++i) {
    const uint8_t idx = static_cast<uint8_t>((((before >> (2 * i)) & 3u) << 2) | ((now >> (2 * i)) & 3u));
    g_counts[i] += kQuad[idx];
  }
}

ISR(USART0_RX_vect) { rx.push(UDR0); }

ISR(USART0_UDRE_vect) {
  uint8_t b;
  if (core.take_output(b)) {
    UDR0 = b;
  } else {
    UCSR0B &= static_cast<uint8_t>(~_BV(UDRIE0));
  }
}

int main() {
  io_init();
  uart_init();
  timers_init();
  sei();
  home();
  int32_t last_counts[4] = {};
  for (;;) {
    uint8_t b;
    while (rx.pop(b)) core.receive(b, millis());
    const uint32_t now = millis();
    core.poll(now);
    if (g_plan) {
      g_plan = false;
      int32_t pos[4], inc[4];
      ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
        for (int i = 0; i < 4; ++i) pos[i] = g_step_pos[i];
      }
      core.plan_steppers(pos, 1e-3f, 10000.0f, inc);
      ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
        for (int i = 0; i < 4; ++i) g_step_inc[i] = inc[i], g_step_target[i] = core.steer_target(i);
      }
    }
    if (g_tick) {
      g_tick = false;
      int16_t per_tick[4];
      int32_t counts[4];
      ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
        for (int i = 0; i < 4; ++i) counts[i] = g_counts[i];
      }
      for (int i = 0; i < 4; ++i) {
        per_tick[i] = static_cast<int16_t>(counts[i] - last_counts[i]);
        last_counts[i] = counts[i];
      }
      core.control_tick(per_tick);
      for (int i = 0; i < 4; ++i) set_motor(i, core.duty(i));
    }
    // Output waiting: let the UDRE interrupt send it.
    if (core.has_output() && (UCSR0B & _BV(UDRIE0)) == 0) {
      ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { UCSR0B |= _BV(UDRIE0); }
    }
  }
}
