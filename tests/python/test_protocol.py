"""rowpilot.protocol / Emulator / emulate: the documented frames byte for
byte, round trips of every type, the decoder across reads and after
garbage, SI conversions, a host session against the emulator in simulated
time and over a pseudo-terminal."""

import math
import os
import select
import time
import tty

import numpy as np
import pytest

import rowpilot
from rowpilot import protocol


def wire(text):
    return bytes.fromhex(text.replace(" ", ""))


# docs/protocol.md, "Examples": each frame and its bytes on the line.
DOCUMENTED = [
    ({"type": "stop", "seq": 3, "reason": 1}, "04 02 04 03 05 01 01 9a b4 00"),
    ({"type": "ack", "seq": 5, "answered_type": 5, "answered_seq": 4}, "04 02 06 05 04 03 05 04 03 54 e0 00"),
    ({"type": "nack", "seq": 6, "answered_type": 5, "answered_seq": 4, "reason": 0}, "04 02 07 06 04 04 05 04 01 03 ab 51 00"),
    ({"type": "error", "seq": 7, "code": 0, "count": 3}, "04 02 08 07 02 03 02 03 03 fb 2b 00"),
]


@pytest.mark.parametrize("frame,line", DOCUMENTED)
def test_the_documented_frames(frame, line):
    assert protocol.encode(frame) == wire(line)
    assert protocol.decode(wire(line)) == [frame]


def test_the_documented_config_is_the_prototypes(prototype):
    line = ("04 02 05 04 03 2a 8b 03 44 03 01 03 64 c8 06 70 17 c0 5d 64 11 60 f0 60 f0 60 f0 60 f0 a0 0f a0 0f a0 0f a0 0f "
            "01 01 01 01 01 01 01 02 26 01 03 92 2e 00")
    assert protocol.encode(protocol.config(prototype, watchdog_ms=200, seq=4)) == wire(line)


def random_frame(kind, rng):
    u = lambda bits: int(rng.integers(0, 2**bits))
    i16 = lambda: [int(x) for x in rng.integers(-32768, 32768, 4)]
    f = {"type": kind, "seq": u(16)}
    if kind == "setpoint":
        f.update(mode=int(rng.integers(0, 6)), angle=i16(), speed=i16(), valid_ms=u(16))
    elif kind == "telemetry":
        f.update(speed=i16(), angle=i16(), faults=u(16), last_seq=u(16), time_ms=u(32), status=u(8), stale_setpoints=u(16))
    elif kind == "heartbeat":
        f.update(time_ms=u(32))
    elif kind == "stop":
        f.update(reason=int(rng.integers(0, 4)))
    elif kind == "config":
        lo = [int(x) for x in rng.integers(-32768, 0, 4)]
        hi = [int(x) for x in rng.integers(1, 32768, 4)]
        f.update(kp=u(16), ki=u(16), kd=u(16), output_limit=int(rng.integers(1, 101)), watchdog_ms=int(rng.integers(20, 2001)),
                 steer_rate=int(rng.integers(1, 10001)), steer_accel=int(rng.integers(1, 65536)), control_tick_hz=100, angle_min=lo,
                 angle_max=hi, home_offset=i16(), brake_decel=int(rng.integers(1, 65536)), flags=int(rng.integers(0, 2)))
    elif kind in ("ack", "nack"):
        f.update(answered_type=int(rng.integers(1, 9)), answered_seq=u(16))
        if kind == "nack":
            f.update(reason=int(rng.integers(0, 3)))
    else:
        f.update(code=int(rng.integers(0, 6)), count=u(16))
    return f


def test_every_type_round_trips_and_the_decoder_resynchronises():
    rng = np.random.default_rng(2)
    frames = [random_frame(kind, rng) for _ in range(50) for kind in protocol.TYPES]
    stream = b"".join(protocol.encode(f) for f in frames)
    assert 0 not in b"".join(protocol.encode(f)[:-1] for f in frames)  # COBS: no zero inside a frame
    d = protocol.Decoder()
    got = []
    # Fed in pieces of any size, with garbage and a corrupted frame in between.
    corrupted = bytearray(protocol.encode(frames[0]))
    corrupted[3] ^= 0x10
    stream = b"\x13\x37garbage\x00" + bytes(corrupted) + stream
    at = 0
    while at < len(stream):
        n = int(rng.integers(1, 40))
        got += d.feed(stream[at:at + n])
        at += n
    assert got == frames
    assert sum(d.errors.values()) == 2 and d.errors.get("bad_crc") == 1


def test_bad_frames_are_refused_naming_the_field(prototype):
    with pytest.raises(rowpilot.BadInput, match="type 'teleport'"):
        protocol.encode({"type": "teleport"})
    with pytest.raises(rowpilot.BadInput, match="setpoint: angle = 40000 is outside -32768 .. 32767"):
        protocol.encode({"type": "setpoint", "angle": [0, 40000, 0, 0]})
    with pytest.raises(rowpilot.BadInput, match="unknown field 'speeds'"):
        protocol.encode({"type": "setpoint", "speeds": [0, 0, 0, 0]})
    with pytest.raises(rowpilot.BadInput, match="seq"):
        protocol.encode({"type": "heartbeat", "seq": 70000})
    with pytest.raises(rowpilot.BadInput, match="heartbeat: time_ms must be an integer, not a float"):
        protocol.encode({"type": "heartbeat", "time_ms": 1.5})
    # numpy integers are integers.
    assert protocol.decode(protocol.encode({"type": "setpoint", "angle": np.array([1, -2, 3, -4], dtype=np.int16)}))[0]["angle"] == [1, -2, 3, -4]
    with pytest.raises(rowpilot.BadInput, match="fit"):
        protocol.setpoint(prototype, "counter-phase", [0.0] * 4, [1000.0] * 4)
    with pytest.raises(rowpilot.BadInput, match="mode"):
        protocol.setpoint(prototype, "sideways", [0.0] * 4, [0.0] * 4)
    with pytest.raises(rowpilot.BadInput, match="data must be bytes"):
        protocol.decode(5)
    with pytest.raises(rowpilot.BadInput, match="encode: frame"):
        protocol.encode([("type", "stop")])
    with pytest.raises(rowpilot.BadInput, match="valid_ms"):
        protocol.setpoint(prototype, "crab", [0.0] * 4, [0.0] * 4, valid_ms=-1)
    with pytest.raises(rowpilot.BadInput, match="watchdog_ms"):
        rowpilot.Emulator(prototype, watchdog_ms="fast")
    with pytest.raises(rowpilot.BadInput, match="now_ms"):
        rowpilot.Emulator(prototype).advance(-5)
    # Its clock only goes forward, and by an hour at most in one call.
    e = rowpilot.Emulator(prototype)
    e.advance(1000)
    assert e.now_ms == 1000
    with pytest.raises(rowpilot.BadInput, match="now_ms = 999 is outside 1000 .. 3601000"):
        e.advance(999)
    with pytest.raises(rowpilot.BadInput, match="now_ms"):
        e.receive(b"", 2**31 + 1000)
    # Any buffer is bytes.
    line = protocol.encode({"type": "heartbeat", "time_ms": 7})
    assert protocol.decode(bytearray(line)) == protocol.decode(memoryview(line)) == protocol.decode(line)
    released = memoryview(line)
    released.release()
    with pytest.raises(ValueError):
        protocol.decode(released)

    # What a Python object makes as it is asked for is held while it is read.
    class Fresh(dict):
        def __getitem__(self, key):
            return [1, 2, 3, 4] if key == "angle" else dict.__getitem__(self, key)

    assert protocol.decode(protocol.encode(Fresh(type="setpoint", angle=None)))[0]["angle"] == [1, 2, 3, 4]

    # An __index__ that raises: its own exception, not a wrong value.
    class Bad:
        def __index__(self):
            raise OverflowError("no index")

    with pytest.raises(OverflowError, match="no index"):
        protocol.encode({"type": "setpoint", "angle": [Bad(), 0, 0, 0]})
    # A frame of a known type with a field out of its range decodes as a drop, not a frame.
    d = protocol.Decoder()
    assert d.feed(protocol.encode({"type": "stop", "reason": 9})) == [] and d.errors == {"bad_payload": 1}


def test_si_wheels_go_to_the_wire_and_back_within_a_step(prototype):
    angles, speeds, ok = rowpilot.ik(prototype, [[1.0, 0.0, 0.8]])
    sp = protocol.setpoint(prototype, "counter-phase", angles[0], speeds[0], valid_ms=100, seq=9)
    assert sp["type"] == "setpoint" and sp["mode"] == 0 and sp["valid_ms"] == 100
    a, s = protocol.wheels(prototype, sp)
    np.testing.assert_allclose(a, angles[0], atol=math.radians(60) / 4000)
    np.testing.assert_allclose(s, speeds[0], atol=0.0085085 / 16)



def session(emulator, frames, until_ms, step_ms=10):
    """Sends the frames at t = 0 and runs the emulator to until_ms; every frame it answered."""
    emulator.receive(b"".join(protocol.encode(f) for f in frames), 0)
    d = protocol.Decoder()
    out = []
    for t in range(step_ms, until_ms + 1, step_ms):
        emulator.advance(t)
        out += d.feed(emulator.take_output())
    return out


def test_a_host_session_against_the_emulator_in_simulated_time(prototype):
    e = rowpilot.Emulator(prototype)
    angles, speeds, _ = rowpilot.ik(prototype, [[0.5, 0.0, 0.0]])
    frames = [protocol.config(prototype, seq=0), protocol.setpoint(prototype, "counter-phase", angles[0], speeds[0], seq=1)]
    replies = session(e, frames, 100)
    acks = [f for f in replies if f["type"] == "ack"]
    assert acks and acks[0]["answered_seq"] == 0 and acks[0]["answered_type"] == 5
    # Kept alive by heartbeats for a second, the wheels come up to the setpoint.
    d = protocol.Decoder()
    telemetry = []
    for t in range(110, 1500, 10):
        if t % 100 == 0:
            e.receive(protocol.encode({"type": "setpoint", "seq": t, "mode": 0, "angle": frames[1]["angle"],
                                       "speed": frames[1]["speed"], "valid_ms": 0}), t)
        e.advance(t)
        telemetry += [f for f in d.feed(e.take_output()) if f["type"] == "telemetry"]
    last = telemetry[-1]
    # Without home switches the steering counts from its power-up angle: "not homed" stays, as on the Mega.
    assert protocol.faults(last["faults"]) == ["not homed"]
    np.testing.assert_allclose(protocol.wheels(prototype, last)[1], speeds[0], rtol=0.05)
    # Silence: the watchdog stops the wheels and says so.
    replies = []
    for t in range(1500, 2000, 10):
        e.advance(t)
        replies += d.feed(e.take_output())
    assert "watchdog" in protocol.faults([f for f in replies if f["type"] == "telemetry"][-1]["faults"])


def test_emulate_serves_a_pseudo_terminal(prototype):
    with rowpilot.emulate(prototype) as em:
        assert em.path.startswith("/dev/pts/") and em.running
        fd = os.open(em.path, os.O_RDWR | os.O_NOCTTY)
        try:
            tty.setraw(fd)
            os.write(fd, protocol.encode(protocol.config(prototype, seq=42)))
            d = protocol.Decoder()
            frames = []
            deadline = time.monotonic() + 5.0
            while time.monotonic() < deadline and not any(f["type"] == "ack" for f in frames):
                if select.select([fd], [], [], 0.1)[0]:
                    frames += d.feed(os.read(fd, 4096))
        finally:
            os.close(fd)
        ack = [f for f in frames if f["type"] == "ack"]
        assert ack and ack[0]["answered_seq"] == 42
        assert em.frames_received >= 1
    assert not em.running
    with pytest.raises(rowpilot.BadInput, match="watchdog_ms"):
        rowpilot.emulate(prototype, watchdog_ms=5)
