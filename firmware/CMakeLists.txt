# The Mega firmware. Its hardware-independent core (firmware/core/) is a
# header-only library the host tests compile; the AVR binary is built by
# avr-gcc when it is installed (scripts/setup.sh installs gcc-avr and
# avr-libc), with a size report that fails the build above half the chip.
add_library(rowpilot_firmware_core INTERFACE)
add_library(rowpilot::firmware_core ALIAS rowpilot_firmware_core)
target_include_directories(rowpilot_firmware_core INTERFACE core)
target_link_libraries(rowpilot_firmware_core INTERFACE rowpilot::link_protocol)

find_program(AVR_GXX avr-g++)
find_program(AVR_OBJCOPY avr-objcopy)
find_program(AVR_SIZE avr-size)
if(AVR_GXX AND AVR_OBJCOPY AND AVR_SIZE)
  set(FW_ELF ${CMAKE_BINARY_DIR}/firmware/rowpilot_mega.elf)
  set(FW_HEX ${CMAKE_BINARY_DIR}/firmware/rowpilot_mega.hex)
  set(FW_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/avr/main.cpp)
  file(GLOB FW_HEADERS ${CMAKE_CURRENT_SOURCE_DIR}/avr/*.hpp ${CMAKE_CURRENT_SOURCE_DIR}/core/*.hpp
       ${PROJECT_SOURCE_DIR}/link/protocol/include/rowpilot/link/protocol/*.hpp)
  add_custom_command(
    OUTPUT ${FW_ELF} ${FW_HEX}
    COMMAND ${AVR_GXX} -mmcu=atmega2560 -DF_CPU=16000000UL -Os -std=gnu++14 -ffreestanding -fno-exceptions -fno-rtti
            -fno-threadsafe-statics -Wall -Wextra -Wno-attributes -Werror
            -I${CMAKE_CURRENT_SOURCE_DIR}/core -I${CMAKE_CURRENT_SOURCE_DIR}/avr -I${PROJECT_SOURCE_DIR}/link/protocol/include
            ${FW_SOURCES} -o ${FW_ELF}
    COMMAND ${AVR_OBJCOPY} -O ihex -R .eeprom ${FW_ELF} ${FW_HEX}
    COMMAND ${CMAKE_COMMAND} -DELF=${FW_ELF} -DAVR_SIZE=${AVR_SIZE} -P ${CMAKE_CURRENT_SOURCE_DIR}/size_check.cmake
    DEPENDS ${FW_SOURCES} ${FW_HEADERS} ${CMAKE_CURRENT_SOURCE_DIR}/size_check.cmake
    COMMENT "avr-gcc: firmware for the ATmega2560"
    VERBATIM)
  add_custom_target(firmware ALL DEPENDS ${FW_ELF})
  # Flashing a real board (not run in CI): cmake --build <dir> --target flash -- PORT=/dev/ttyACM0
  find_program(AVRDUDE avrdude)
  set(ROWPILOT_MEGA_PORT "/dev/ttyACM0" CACHE STRING "Serial port of the Mega for the flash target")
  add_custom_target(flash
    COMMAND ${AVRDUDE} -p atmega2560 -c wiring -P ${ROWPILOT_MEGA_PORT} -b 115200 -D -U flash:w:${FW_HEX}:i
    DEPENDS firmware
    COMMENT "avrdude: flashing ${FW_HEX} to the Mega on ${ROWPILOT_MEGA_PORT}")
else()
  message(STATUS "avr-gcc not found: the Mega firmware is not built (scripts/setup.sh installs gcc-avr and avr-libc)")
endif()

# Firmware in the loop: the real .elf on simavr with the actuators modelled
# (host library; needs libsimavr-dev, installed by scripts/setup.sh).
pkg_check_modules(SIMAVR IMPORTED_TARGET simavr)
if(SIMAVR_FOUND AND TARGET firmware)
  add_library(rowpilot_firmware_sim sim/src/avr_board.cpp)
  add_library(rowpilot::firmware_sim ALIAS rowpilot_firmware_sim)
  target_include_directories(rowpilot_firmware_sim PUBLIC sim/include)
  target_link_libraries(rowpilot_firmware_sim PUBLIC rowpilot::vehicle_model rowpilot::link_protocol PRIVATE PkgConfig::SIMAVR elf rowpilot_warnings)
  # simavr's C headers: not ours to warn about.
  target_include_directories(rowpilot_firmware_sim SYSTEM PRIVATE ${SIMAVR_INCLUDE_DIRS})
  target_compile_definitions(rowpilot_firmware_sim PUBLIC ROWPILOT_FIRMWARE_ELF="${FW_ELF}")
  add_dependencies(rowpilot_firmware_sim firmware)
  set(ROWPILOT_HAVE_FIRMWARE_SIM ON PARENT_SCOPE)
endif()

# The firmware on the host: its core in simulated time with modelled
# actuators (the emulator), and the emulator served on a pseudo-terminal.
add_library(rowpilot_firmware_host host/src/emulator.cpp host/src/emulator_pty.cpp)
add_library(rowpilot::firmware_host ALIAS rowpilot_firmware_host)
target_include_directories(rowpilot_firmware_host PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/host/include>)
target_link_libraries(rowpilot_firmware_host PUBLIC rowpilot::link rowpilot::vehicle_model PRIVATE $<BUILD_INTERFACE:rowpilot::firmware_core> $<BUILD_INTERFACE:rowpilot_warnings>)
