"""CONFIG and SETPOINT from the documents alone: each field computed from a
vehicle profile's YAML with the formulas of docs/protocol.md ("Units" and "CONFIG"),
framed as its "Frame" and "Framing" sections say (CRC-16/CCITT-FALSE, COBS),
compared byte for byte with what rowpilot sends. Nothing here reads
rowpilot's code: the profile is read with PyYAML, the arithmetic is the
document's, the rounding its halves-away-from-zero rule."""

import glob
import math
import pathlib
import random
import struct

import pytest
import yaml

import rowpilot
from rowpilot import protocol

ROOT = pathlib.Path(__file__).resolve().parents[2]
EXAMPLES = sorted(glob.glob(str(ROOT / "examples/vehicles/*.yaml")))


def nearest(x):
    """docs/protocol.md, Units: to the nearest integer, halves away from zero."""
    return int(math.copysign(math.floor(abs(x) + 0.5), x))


def crc16_ccitt_false(data):
    crc = 0xFFFF
    for byte in data:
        crc ^= byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) & 0xFFFF if crc & 0x8000 else (crc << 1) & 0xFFFF
    return crc


def cobs(data):
    out, block = bytearray(), bytearray()
    for byte in data:
        if byte == 0:
            out += bytes([len(block) + 1]) + block
            block = bytearray()
        else:
            block.append(byte)
            if len(block) == 254:
                out += b"\xff" + block
                block = bytearray()
    return bytes(out + bytes([len(block) + 1]) + block) + b"\x00"


def units(profile):
    """docs/protocol.md, Units: steps per radian S and encoder counts per wheel turn C."""
    sp, enc = profile["stepper"], profile["encoder"]
    return sp["steps_per_rev"] * sp["microsteps"] * sp["gear_ratio"] / (2 * math.pi), enc["ppr"] * enc["quadrature"] * enc["gear_ratio"]


def documented_config(profile, watchdog_ms, seq):
    """The CONFIG frame on the line, from the tables of docs/protocol.md."""
    st, ctl, drive = profile["steering"], profile["control"], profile["drive"]
    rad = math.pi / 180.0
    steps_per_rad, counts_per_turn = units(profile)
    u = ctl["tick_hz"] / counts_per_turn * 2 * math.pi * profile["geometry"]["wheel_radius_m"]
    lo = nearest(st["angle_min_deg"] * rad * steps_per_rad)
    hi = nearest(st["angle_max_deg"] * rad * steps_per_rad)
    home = [nearest(d * rad * steps_per_rad) for d in st.get("home_offset_deg", [0, 0, 0, 0])]
    decel = drive.get("brake_decel_mps2", drive["max_accel_mps2"])
    payload = struct.pack(
        "<HHHBHHHH4h4h4hHB",
        nearest(ctl["pid_kp"] * u * 65536),
        nearest(ctl["pid_ki"] * u * 65536),
        nearest(ctl["pid_kd"] * u * 65536),
        nearest(min(max(ctl["pid_output_limit"], 0.0), 1.0) * 100),
        watchdog_ms,
        nearest(st["rate_max_deg_s"] * rad * steps_per_rad),
        nearest(st["accel_max_deg_s2"] * rad * steps_per_rad),
        100,
        *([lo] * 4),
        *([hi] * 4),
        *home,
        nearest(max(1.0, decel / ctl["tick_hz"] / u * 16)),
        1 if drive.get("driver_brake", False) else 0,
    )
    assert len(payload) == 42  # docs/protocol.md: CONFIG, 42 bytes
    frame = struct.pack("<BBHB", 2, 0x05, seq, len(payload)) + payload
    return cobs(frame + struct.pack("<H", crc16_ccitt_false(frame)))


def variants(path):
    """The example profile as it is, and with every CONFIG field moved off
    its default: gains with kd, an output limit on a half (12.5 %), home
    offsets, a narrower range, other steppers and encoders, a braking rate
    of its own and the drivers' brake input."""
    base = yaml.safe_load(pathlib.Path(path).read_text())
    yield "as it is", base
    v = yaml.safe_load(pathlib.Path(path).read_text())
    v["control"].update(pid_kp=0.4, pid_ki=2.25, pid_kd=0.01, pid_output_limit=0.125)
    v["steering"].update(angle_min_deg=-45, angle_max_deg=52.5, rate_max_deg_s=75, accel_max_deg_s2=250,
                         home_offset_deg=[1.5, -2.25, 0.0075, 3])
    v["stepper"].update(microsteps=4)
    v["encoder"].update(ppr=512)
    v["drive"].update(brake_decel_mps2=1.3, driver_brake=True)
    yield "every field moved", v


@pytest.mark.parametrize("path", EXAMPLES, ids=[pathlib.Path(p).stem for p in EXAMPLES])
def test_config_from_the_documents_is_what_rowpilot_sends(path, tmp_path):
    assert EXAMPLES, "no example profiles"
    for name, profile in variants(path):
        text = yaml.safe_dump(profile)
        vehicle = rowpilot.Vehicle.from_yaml(text, str(tmp_path / "profile.yaml"))
        for watchdog_ms in (20, 200, 2000):
            want = documented_config(profile, watchdog_ms, seq=4)
            got = protocol.encode(protocol.config(vehicle, watchdog_ms=watchdog_ms, seq=4))
            assert got == want, "%s (%s), watchdog %d ms:\n rowpilot %s\n the docs %s" % (
                pathlib.Path(path).name, name, watchdog_ms, got.hex(" "), want.hex(" "))


def test_halves_round_away_from_zero():
    assert [nearest(x) for x in (2.5, -2.5, 0.5, -0.5, 12.5, 1.49)] == [3, -3, 1, -1, 13, 1]


def documented_setpoint(profile, mode, angles_rad, speeds_mps, valid_ms, seq):
    """A SETPOINT on the line from SI wheel values, by docs/protocol.md's Units table."""
    ctl = profile["control"]
    steps_per_rad, counts_per_turn = units(profile)
    r = profile["geometry"]["wheel_radius_m"]
    angles = [nearest(a * steps_per_rad) for a in angles_rad]
    speeds = [nearest(v / r / (2 * math.pi) * counts_per_turn / ctl["tick_hz"] * 16) for v in speeds_mps]
    payload = struct.pack("<B4h4hH", protocol.MODES.index(mode), *angles, *speeds, valid_ms)
    frame = struct.pack("<BBHB", 2, 0x01, seq, len(payload)) + payload
    return cobs(frame + struct.pack("<H", crc16_ccitt_false(frame)))


@pytest.mark.parametrize("path", EXAMPLES, ids=[pathlib.Path(p).stem for p in EXAMPLES])
def test_setpoints_from_the_documents_are_what_rowpilot_sends(path):
    profile = yaml.safe_load(pathlib.Path(path).read_text())
    vehicle = rowpilot.Vehicle.load(path)
    st = profile["steering"]
    lo, hi = math.radians(st["angle_min_deg"]), math.radians(st["angle_max_deg"])
    rng = random.Random(5)
    for k in range(500):
        mode = protocol.MODES[k % len(protocol.MODES)]
        angles = [rng.uniform(0.98 * lo, 0.98 * hi) for _ in range(4)]
        speeds = [rng.uniform(-1.0, 1.0) * profile["drive"]["max_speed_mps"] for _ in range(4)]
        valid_ms = rng.randrange(0, 65536)
        want = documented_setpoint(profile, mode, angles, speeds, valid_ms, seq=k)
        got = protocol.encode(protocol.setpoint(vehicle, mode, angles, speeds, valid_ms=valid_ms, seq=k))
        assert got == want, "%s: %s %s %s" % (mode, angles, speeds, valid_ms)
