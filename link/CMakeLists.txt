# link/protocol is header-only and freestanding (shared with the firmware);
# the host side of link/ (serial port, streamer, emulator) comes next.
add_library(rowpilot_link_protocol INTERFACE)
add_library(rowpilot::link_protocol ALIAS rowpilot_link_protocol)
target_include_directories(rowpilot_link_protocol INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/protocol/include>)

# Proof that the protocol needs no hosted library: compile it freestanding,
# without exceptions or RTTI, as the AVR build will.
add_library(rowpilot_link_protocol_freestanding OBJECT protocol/freestanding_check.cpp)
target_link_libraries(rowpilot_link_protocol_freestanding PRIVATE rowpilot_link_protocol rowpilot_warnings)
target_compile_options(rowpilot_link_protocol_freestanding PRIVATE -ffreestanding -fno-exceptions -fno-rtti)

# Host side: serial port (termios), pseudo-terminals, firmware emulator.
add_library(rowpilot_link src/serial_port.cpp src/wire_units.cpp src/stream_session.cpp src/streamer.cpp src/stream_log.cpp)
add_library(rowpilot::link ALIAS rowpilot_link)
target_include_directories(rowpilot_link PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
# The emulator runs the firmware's own core (firmware/core/, header-only).
target_link_libraries(rowpilot_link PUBLIC rowpilot::link_protocol rowpilot::vehicle_model PRIVATE $<BUILD_INTERFACE:rowpilot_warnings>)
