// rowpilot firmware for the Arduino Mega 2560 (ATmega2560, 16 MHz),
// register-level, no Arduino core. The protocol, watchdog, PID loops and
// step planning are firmware/core/ (host-tested); this file is the hardware:
//   Timer0  1 kHz system tick (milliseconds, 100 Hz control tick, step planning)
//   Timer1  20 kHz step pulses (phase accumulators), on while an axis steps
//   Timer3/4 20 kHz PWM to the four motor drivers
//   Timer5  free-running at 4 us per count: encoder edge timing at low speed
//   PCINT0  quadrature decoding of the four encoders on port B
//   USART0  115200 8N1, interrupt-driven ring buffers
// Encoders: a pin-change interrupt on every edge of the four A lines (2x
// decoding; B gives the direction), counted in bytes that the 1 kHz tick
// folds into the control tick's counts; each count is worth 2 of the
// profile's 4x counts. Below about 0.4 m/s a wheel's rising A edges are also timed
// (EdgeSpeed in the core: counts per tick at speed, edge timing when slow).
// Edge budget and what was measured in simavr: docs/firmware.md.

#include <avr/interrupt.h>
#include <avr/io.h>
#include <util/atomic.h>

#include "firmware_core.hpp"
#include "pins.hpp"

namespace {

using rowpilot::firmware::Core;
using rowpilot::firmware::EdgeSpeed;
using rowpilot::firmware::EdgeWindow;
using rowpilot::firmware::Ring;

Core core;
Ring rx;

volatile uint32_t g_ms = 0;
volatile uint8_t g_ticks = 0;  // 100 Hz control ticks elapsed (wraps)
volatile bool g_plan = false;  // 250 Hz step planning due

// Encoders, in three stages so that the pin-change ISR stays short: it counts
// signed A edges in bytes (at most 30 per millisecond at the drive's top
// speed), the 1 kHz tick folds them into the control tick's 16-bit counts,
// and the control tick's boundary copies those for the main loop.
volatile int8_t g_ms_edges[4] = {};
volatile int16_t g_edges[4] = {};       // since the last control tick
volatile int16_t g_tick_edges[4] = {};  // the edges of the last whole 10 ms tick
volatile uint8_t g_last_b = 0;
// Edge timing: the A bits of the wheels being timed (set by the main loop);
// the Timer5 count at each one's last rising A edge and its edge count then,
// first within the millisecond, then within the control tick, then for the
// last whole tick with Timer5 at its end.
volatile uint8_t g_time_mask = 0x55;
volatile uint8_t g_ms_stamped = 0;
volatile uint16_t g_ms_stamp[4] = {};
volatile int8_t g_ms_stamp_edges[4] = {};
volatile uint8_t g_stamped = 0;
volatile uint16_t g_stamp[4] = {};
volatile int16_t g_stamp_edges[4] = {};
volatile uint8_t g_tick_stamped = 0;
volatile uint16_t g_tick_stamp[4] = {};
volatile int16_t g_tick_stamp_edges[4] = {};
volatile uint16_t g_tick_end = 0;
EdgeSpeed g_speed[4];

// Steppers, in 16 bits (±60 deg is ±4,000 steps): the axes stepping (bit i),
// their DIR bits (PORTA, set = positive), position, target, and the phase
// accumulator the 20 kHz ISR advances by the increment (a step on each carry).
volatile uint8_t g_step_run = 0;
volatile uint8_t g_step_dir = 0;
volatile int16_t g_step_pos[4] = {};
volatile int16_t g_step_target[4] = {};
volatile uint16_t g_step_inc[4] = {};
uint16_t g_step_acc[4] = {};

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
  // Timer1: CTC, /8, 100 counts = 50 us.
  TCCR1A = 0;
  TCCR1B = _BV(WGM12) | _BV(CS11);
  OCR1A = 99;
  TIMSK1 = 0;  // enabled while an axis steps (the main loop's step planning)
  // Timer3 (OC3A/B/C) and Timer4 (OC4A): fast PWM mode 14, TOP = ICRn, no prescaler.
  TCCR3A = _BV(COM3A1) | _BV(COM3B1) | _BV(COM3C1) | _BV(WGM31);
  TCCR3B = _BV(WGM33) | _BV(WGM32) | _BV(CS30);
  ICR3 = pins::kPwmTop;
  TCCR4A = _BV(COM4A1) | _BV(WGM41);
  TCCR4B = _BV(WGM43) | _BV(WGM42) | _BV(CS40);
  ICR4 = pins::kPwmTop;
  OCR3A = OCR3B = OCR3C = OCR4A = 0;
  // Timer5: normal mode, /64: 4 us per count, wraps every 262 ms.
  TCCR5A = 0;
  TCCR5B = _BV(CS51) | _BV(CS50);
}

void io_init() {
  DDRE |= _BV(PE3) | _BV(PE4) | _BV(PE5);
  DDRH |= _BV(PH3);
  DDRC |= pins::kMotorDirMask;
  DDRA = 0xFF;  // STEP and DIR
  DDRB = 0x00;
  PORTB = 0xFF;  // encoder inputs with pull-ups
  DDRL &= static_cast<uint8_t>(~(pins::kHomeMask | pins::kHomeEnableMask | pins::kEStopMask));
  // Home switches, the homing jumper and the E-stop input, pulled up: an
  // E-stop wire that breaks reads as pressed only with a normally-closed
  // contact to ground, which docs/firmware.md asks for.
  PORTL |= pins::kHomeMask | pins::kHomeEnableMask | pins::kEStopMask;
  DDRL |= pins::kBrakeMask;
  PORTL &= static_cast<uint8_t>(~pins::kBrakeMask);
  g_last_b = PINB;
  PCMSK0 = 0x55;  // the A lines: PB0, PB2, PB4, PB6
  PCICR = _BV(PCIE0);
}

void set_motor(int i, float duty) {
  const bool reverse = duty < 0.0f;
  const float mag = reverse ? -duty : duty;
  const uint16_t ocr = static_cast<uint16_t>((mag > 1.0f ? 1.0f : mag) * pins::kPwmTop);
  if (reverse)
    PORTC |= static_cast<uint8_t>(1u << i);
  else
    PORTC &= static_cast<uint8_t>(~(1u << i));
  switch (i) {
    case 0:
      OCR3A = ocr;
      break;
    case 1:
      OCR3B = ocr;
      break;
    case 2:
      OCR3C = ocr;
      break;
    default:
      OCR4A = ocr;
      break;
  }
}

}  // namespace

// One wheel's millisecond of edges into the control tick's counts, with
// interrupts held off only for that wheel.
template <uint8_t I>
__attribute__((always_inline)) inline void fold_edges() {
  const uint8_t bit = static_cast<uint8_t>(1u << (2 * I));
  cli();
  const int8_t e = g_ms_edges[I];
  g_ms_edges[I] = 0;
  if (g_ms_stamped & bit) {
    g_ms_stamped &= static_cast<uint8_t>(~bit);
    g_stamp[I] = g_ms_stamp[I];
    g_stamp_edges[I] = static_cast<int16_t>(g_edges[I] + g_ms_stamp_edges[I]);
    g_stamped |= bit;
  }
  g_edges[I] = static_cast<int16_t>(g_edges[I] + e);
  sei();
}

// Byte counters, not g_ms % n: a 32-bit modulo is a software division of
// some 600 cycles. The tick takes the encoder counts at its boundary, so that
// every control tick measures exactly 10 ms however late the main loop is.
// Interrupts stay enabled inside (ISR_NOBLOCK): encoder edges must not wait.
ISR(TIMER0_COMPA_vect, ISR_NOBLOCK) {
  static uint8_t to_plan = 0, to_tick = 0;
  ++g_ms;
  fold_edges<0>();
  fold_edges<1>();
  fold_edges<2>();
  fold_edges<3>();
  if (++to_plan == 4) to_plan = 0, g_plan = true;
  if (++to_tick == 10) {
    to_tick = 0;
    cli();
    g_tick_end = TCNT5;
    for (uint8_t i = 0; i < 4; ++i) {
      g_tick_edges[i] = g_edges[i], g_edges[i] = 0;
      g_tick_stamp[i] = g_stamp[i], g_tick_stamp_edges[i] = g_stamp_edges[i];
    }
    g_tick_stamped = g_stamped, g_stamped = 0;
    sei();
    ++g_ticks;
  }
}

// One axis of the step ISR, unrolled with constant bits (a variable shift is
// a loop on the AVR).
template <uint8_t I>
__attribute__((always_inline)) inline void step_axis(uint8_t run, uint8_t dir, uint8_t& pulse, uint8_t& arrived) {
  const uint8_t bit = static_cast<uint8_t>(1u << I);
  if ((run & bit) == 0) return;
  const int16_t pos = g_step_pos[I];
  if (pos == g_step_target[I]) {
    arrived |= bit;
    return;
  }
  const uint16_t before = g_step_acc[I];
  const uint16_t after = static_cast<uint16_t>(before + g_step_inc[I]);
  g_step_acc[I] = after;
  if (after >= before) return;  // no carry: no step in this period
  pulse |= static_cast<uint8_t>(1u << pins::kStepBit[I]);
  g_step_pos[I] = static_cast<int16_t>((dir & (1u << pins::kDirBit[I])) ? pos + 1 : pos - 1);
}

// 20 kHz while an axis steps: end the previous STEP pulses, then advance each
// stepping axis's phase accumulator and start this period's pulses (each 50
// us long, so up to 10,000 steps/s). 16-bit state and a handful of registers:
// the ISR is short, and off when no axis moves (at 20 kHz, every register it
// saves costs 0.5 % of the CPU). An axis at its target stops and leaves the run mask.
ISR(TIMER1_COMPA_vect) {
  // Encoder edges must not wait for this: mask only this interrupt (it must
  // not nest in itself) and let the others in.
  TIMSK1 &= static_cast<uint8_t>(~_BV(OCIE1A));
  sei();
  PORTA &= static_cast<uint8_t>(~pins::kStepMask);
  const uint8_t run = g_step_run, dir = g_step_dir;
  uint8_t pulse = 0, arrived = 0;
  step_axis<0>(run, dir, pulse, arrived);
  step_axis<1>(run, dir, pulse, arrived);
  step_axis<2>(run, dir, pulse, arrived);
  step_axis<3>(run, dir, pulse, arrived);
  cli();
  g_step_run &= static_cast<uint8_t>(~arrived);
  if (pulse != 0) {
    PORTA = static_cast<uint8_t>((PORTA & ~pins::kDirMask) | dir);
    __builtin_avr_delay_cycles(8);  // DIR setup before STEP: 0.5 us
    PORTA |= pulse;
  }
  // Running on while an axis steps, and one more period to end the pulses.
  if (g_step_run != 0 || pulse != 0) TIMSK1 |= _BV(OCIE1A);
}

// On an A edge the wheel moved forward when A and B now differ (A rises
// with B low, falls with B high), backward when they are equal.
ISR(PCINT0_vect) {
  const uint8_t now = PINB;
  const uint8_t changed = static_cast<uint8_t>(now ^ g_last_b);
  g_last_b = now;
  const uint8_t ab = static_cast<uint8_t>(now ^ (now >> 1));  // bit 2i: A_i xor B_i
  if (changed & 0x01) g_ms_edges[0] = static_cast<int8_t>(g_ms_edges[0] + ((ab & 0x01) ? 1 : -1));
  if (changed & 0x04) g_ms_edges[1] = static_cast<int8_t>(g_ms_edges[1] + ((ab & 0x04) ? 1 : -1));
  if (changed & 0x10) g_ms_edges[2] = static_cast<int8_t>(g_ms_edges[2] + ((ab & 0x10) ? 1 : -1));
  if (changed & 0x40) g_ms_edges[3] = static_cast<int8_t>(g_ms_edges[3] + ((ab & 0x40) ? 1 : -1));
  // Rising A edges of the wheels being timed (slow ones: few edges, so the
  // extra work is rare; at speed the mask is 0 and this is one test).
  const uint8_t timed = static_cast<uint8_t>(changed & now & g_time_mask);
  if (timed != 0) {
    const uint16_t t = TCNT5;
    if (timed & 0x01) g_ms_stamp[0] = t, g_ms_stamp_edges[0] = g_ms_edges[0];
    if (timed & 0x04) g_ms_stamp[1] = t, g_ms_stamp_edges[1] = g_ms_edges[1];
    if (timed & 0x10) g_ms_stamp[2] = t, g_ms_stamp_edges[2] = g_ms_edges[2];
    if (timed & 0x40) g_ms_stamp[3] = t, g_ms_stamp_edges[3] = g_ms_edges[3];
    g_ms_stamped |= timed;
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
  // Homing, when enabled by grounding PL7 (D42): after the first valid
  // CONFIG the core's HomingAxis runs in the step planning below while
  // frames go on. Jumper open: the power-up position is step 0 and
  // TELEMETRY keeps the "not homed" fault.
  core.set_home_switches((PINL & pins::kHomeEnableMask) == 0);
  uint8_t last_tick = g_ticks;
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
      // Soft floating point on the AVR: planning costs about 2,000 cycles per
      // moving axis, so it runs at 250 Hz (a few per cent of the CPU).
      const uint8_t home_closed = static_cast<uint8_t>(~PINL & pins::kHomeMask);
      const uint8_t zeroed = core.plan_steppers(pos, home_closed, 4e-3f, 20000.0f, inc);
      uint8_t run = 0, dir = 0;
      int16_t shift[4];
      uint16_t mag[4];
      int16_t target[4];
      for (int i = 0; i < 4; ++i) {
        shift[i] = (zeroed & (1u << i)) ? static_cast<int16_t>(core.zero_shift(i)) : 0;
        pos[i] -= shift[i];
        const int32_t t = core.steer_target(i);
        target[i] = static_cast<int16_t>(t > 32767 ? 32767 : (t < -32767 ? -32767 : t));
        const int32_t v = inc[i] < 0 ? -inc[i] : inc[i];
        mag[i] = static_cast<uint16_t>(v > 32768 ? 32768 : v);  // at most a step every other period
        if (v != 0 && pos[i] != target[i]) run |= static_cast<uint8_t>(1u << i);
        if (inc[i] > 0) dir |= static_cast<uint8_t>(1u << pins::kDirBit[i]);
      }
      ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
        for (int i = 0; i < 4; ++i) g_step_inc[i] = mag[i], g_step_target[i] = target[i];
        g_step_dir = dir;
        g_step_run = run;
        if (run != 0) TIMSK1 |= _BV(OCIE1A);
      }
      // Homing re-based these axes (they are out of the run mask now).
      // Apart, and only then: every cycle with interrupts off delays the
      // encoder ISR, which must read B within 17 us at 5 m/s.
      if (zeroed != 0) {
        ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
          for (int i = 0; i < 4; ++i) g_step_pos[i] = static_cast<int16_t>(g_step_pos[i] - shift[i]);
        }
      }
    }
    const uint8_t ticks_now = g_ticks;
    if (ticks_now != last_tick) {
      EdgeWindow w[4];
      uint8_t stamped, ticks;
      ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
        ticks = g_ticks;
        stamped = g_tick_stamped;
        for (int i = 0; i < 4; ++i) {
          w[i].edges = g_tick_edges[i];
          w[i].stamp = g_tick_stamp[i];
          w[i].edges_at_stamp = g_tick_stamp_edges[i];
          w[i].end = g_tick_end;
        }
      }
      const bool gap = static_cast<uint8_t>(ticks - last_tick) != 1;  // a tick went by unseen
      last_tick = ticks;
      float per_tick[4];
      uint8_t mask = 0;
      for (int i = 0; i < 4; ++i) {
        const uint8_t a_bit = static_cast<uint8_t>(1u << (2 * i));
        w[i].stamped = (stamped & a_bit) != 0;
        w[i].gap = gap;
        // 2x decoding: each A edge is two of the profile's 4x counts.
        per_tick[i] = 2.0f * g_speed[i].update(w[i], 2500.0f);
        if (g_speed[i].timing()) mask |= a_bit;
      }
      g_time_mask = mask;
      // The E-stop is read at every tick, before the duties: pressed, the
      // drive is cut at this tick.
      int32_t held[4];
      ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
        for (int i = 0; i < 4; ++i) held[i] = g_step_pos[i];
      }
      core.set_estop((PINL & pins::kEStopMask) == 0, held);
      core.control_tick(per_tick);
      for (int i = 0; i < 4; ++i) set_motor(i, core.duty(i));
      if (core.brake())
        PORTL |= pins::kBrakeMask;
      else
        PORTL &= static_cast<uint8_t>(~pins::kBrakeMask);
    }
    // Output waiting: let the UDRE interrupt send it.
    if (core.has_output() && (UCSR0B & _BV(UDRIE0)) == 0) {
      ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { UCSR0B |= _BV(UDRIE0); }
    }
  }
}
