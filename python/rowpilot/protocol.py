"""The wire protocol between a host and the Mega firmware (docs/protocol.md),
version 2: frames as dicts with 'type' (setpoint, telemetry, heartbeat, stop,
config, ack, nack, error), 'seq' and the payload's fields by their documented
names, in the firmware's units (steps, counts per tick x 16, Q0.16 gains).

    encode(frame) -> bytes          the COBS block and its 0x00 delimiter
    decode(data) -> [frame, ...]    every valid frame in the bytes
    Decoder().feed(data)            the same across reads; .errors counts drops
    setpoint(vehicle, mode, angles_rad, speeds_mps, valid_ms, seq)
    config(vehicle, watchdog_ms, seq)
    wheels(vehicle, frame) -> (angles_rad, speeds_mps)
"""

from ._rowpilot.protocol import CONTROL_TICK_HZ, VERSION, Decoder, config, decode, encode, setpoint, wheels  # noqa: F401

TYPES = ("setpoint", "telemetry", "heartbeat", "stop", "config", "ack", "nack", "error")
# SETPOINT's mode numbers, TELEMETRY's fault and status bits, STOP's reasons,
# NACK's reasons and ERROR's codes, as docs/protocol.md numbers them.
MODES = ("counter-phase", "crab", "general", "pivot", "ackermann", "twist")
FAULTS = ("watchdog", "not homed", "stall", "encoder", "no config", "expired", "stopped", "homing", "e-stop")
STATUS = ("received", "e-stop input", "brake")
STOP_REASONS = ("user", "end of plan", "error", "link lost")
NACK_REASONS = ("out of range", "not now", "unsupported")
ERROR_CODES = ("crc", "framing", "length", "version", "type", "internal")


def faults(bits):
    """The names of the fault bits set in a TELEMETRY's `faults`."""
    return [name for i, name in enumerate(FAULTS) if bits & (1 << i)]
