#pragma once
// The Mega 2560 pin map (docs/firmware.md). One place: main.cpp uses only
// these names.
//
//   function              port bits            Arduino pins
//   UART0 (USB)           PE0 RX, PE1 TX       D0, D1
//   motor PWM fl fr rl rr OC3A PE3, OC3B PE4,  D5, D2, D3, D6
//                         OC3C PE5, OC4A PH3
//   motor direction       PC0..PC3             D37, D36, D35, D34
//   encoders A/B          PB0..PB7 (PCINT0-7)  D53/D52 fl, D51/D50 fr, D10/D11 rl, D12/D13 rr
//   stepper STEP          PA0, PA2, PA4, PA6   D22, D24, D26, D28
//   stepper DIR           PA1, PA3, PA5, PA7   D23, D25, D27, D29
//   steering home switch  PL0..PL3 (to ground) D49, D48, D47, D46
//   driver brake output   PL5 (high = brake)   D44
//   emergency stop input  PL6 (to ground)      D43
//   homing enable jumper  PL7 (to ground)      D42

#include <avr/io.h>

namespace pins {

// Timer3/Timer4 fast PWM, TOP = ICRn: 16 MHz / (1 + 799) = 20 kHz, above hearing.
constexpr uint16_t kPwmTop = 799;

constexpr uint8_t kMotorDirMask = 0x0F;        // PORTC bits 0..3, fl fr rl rr
constexpr uint8_t kStepBit[4] = {0, 2, 4, 6};  // PORTA
constexpr uint8_t kDirBit[4] = {1, 3, 5, 7};   // PORTA
constexpr uint8_t kStepMask = 0x55;            // PORTA bits 0, 2, 4, 6
constexpr uint8_t kDirMask = 0xAA;             // PORTA bits 1, 3, 5, 7
constexpr uint8_t kHomeMask = 0x0F;            // PINL bits 0..3, low = at home
constexpr uint8_t kHomeEnableMask = 0x80;      // PINL bit 7, low = home switches fitted: home after the first CONFIG
constexpr uint8_t kEStopMask = 0x40;           // PINL bit 6, low = emergency stop pressed (normally-closed contact to ground)
constexpr uint8_t kBrakeMask = 0x20;           // PORTL bit 5, high = assert the motor drivers' brake input

}  // namespace pins
