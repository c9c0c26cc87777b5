"""A simulated board for the live tests: prints MotionCal's ``Raw:`` lines
from ecompass.simulate (hard and soft iron, noise; Haar-uniform
orientations one after another, ``--motion dance``: a calibration dance
at 100 Hz, or ``--motion six-pose``: the note's HAL procedure at 50 Hz in
``--frame`` on a board mounted by ``--accel-hal``/``--mag-hal``) on a pty's
master side, paced at ``--rate`` lines a second, and stores the 68-byte
calibration packet it receives, decoding it with its own decoder (written
from the layout in docs/references.md section 8, not from
ecompass.motioncal), then echoes Cal1:/Cal2: as MotionCal's sketches do.
``--script FILE`` sends a file's lines instead (a scripted board).

    python live_board.py FD N [--rate HZ] [--seed S] [--motion uniform|dance|six-pose]
        [--frame F] [--accel-hal MAP] [--mag-hal MAP]
        [--split] [--packet-out P] [--log-out J] [--corrupt K] [--bad-echo]
        [--linger S] [--script FILE]
"""

import argparse
import json
import os
import select
import struct
import sys
import time

import numpy as np

import ecompass

HARD_IRON = (40.0, -25.0, 30.0)
SOFT_IRON = ((1.05, 0.03, -0.02), (0.03, 0.97, 0.04), (-0.02, 0.04, 1.0))


#: The dance: the gravity direction spirals pole to pole in DANCE_S seconds
#: (8 loops, spinning about it: ecompass.motion's calibration-dance) and
#: back, sampled at DANCE_HZ, as a board turned briskly through every
#: direction (2 loops a second).
DANCE_S, DANCE_HZ = 4.0, 100.0


#: The six-pose board: seconds per pose and its rate, Hz (the session's
#: STILL_WINDOW of 20 samples fits each hold many times over).
SIX_POSE_HOLD_S, SIX_POSE_HZ = 2.0, 50.0


def board_samples(n, seed, motion="uniform", frame="ned", accel_hal=None, mag_hal=None):
    noise = dict(hard_iron_ut=HARD_IRON, soft_iron=SOFT_IRON, mag_noise_ut=0.3, accel_noise_g=0.002)
    if motion == "uniform":
        return ecompass.simulate("ned", n=n, seed=seed, orientations="uniform", **noise)
    from ecompass import motion as trajectories

    if motion == "six-pose":  # the note's procedure on a board mounted with these mappings
        tr = trajectories.trajectory(
            "six-pose",
            frame=frame,
            hold_s=SIX_POSE_HOLD_S,
            odr_hz=SIX_POSE_HZ,
            duration_s=n / SIX_POSE_HZ,
            seed=seed,
        )
        return trajectories.simulate(tr, seed=seed, accel_hal=accel_hal, mag_hal=mag_hal, **noise)
    tr = trajectories.trajectory(
        "calibration-dance", duration_s=DANCE_S, odr_hz=DANCE_HZ, seed=seed
    )
    there_and_back = [np.r_[x, x[::-1]][:n] for x in (tr.roll_deg, tr.pitch_deg, tr.yaw_deg)]
    if there_and_back[0].size < n:
        raise SystemExit(f"the dance has {there_and_back[0].size} samples, not {n}")
    return ecompass.simulate(
        "ned",
        roll_deg=there_and_back[0],
        pitch_deg=there_and_back[1],
        yaw_deg=there_and_back[2],
        seed=seed,
        **noise,
    )


def crc16_modbus(data):
    crc = 0xFFFF
    for b in data:
        crc ^= b
        for _ in range(8):
            if crc & 1:
                crc = (crc >> 1) ^ 0xA001
            else:
                crc >>= 1
    return crc


def decode(packet):
    """(V, B, W^-1 as 3x3 lists, crc_ok) of a 68-byte packet."""
    assert len(packet) == 68 and packet[0] == 117 and packet[1] == 84
    f = [struct.unpack("<f", packet[2 + 4 * i : 6 + 4 * i])[0] for i in range(16)]
    crc = packet[66] | (packet[67] << 8)
    v, b = f[6:9], f[9]
    d0, d1, d2, o01, o02, o12 = f[10:16]
    w = [[d0, o01, o02], [o01, d1, o12], [o02, o12, d2]]
    return v, b, w, crc == crc16_modbus(packet[:66])


def raw_line(a_g, m_ut):
    a = [int(round(x * 8192)) for x in a_g]
    m = [int(round(x * 10)) for x in m_ut]
    return f"Raw:{a[0]:d},{a[1]:d},{a[2]:d},0,0,0,{m[0]:d},{m[1]:d},{m[2]:d}\r\n"


def main():
    p = argparse.ArgumentParser()
    p.add_argument("fd", type=int)
    p.add_argument("n", type=int)
    p.add_argument("--rate", type=float, default=100.0)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--packet-out")
    p.add_argument("--corrupt", type=int, default=0, help="every K-th line cut or garbled")
    p.add_argument("--bad-echo", action="store_true")
    p.add_argument("--linger", type=float, default=0.0, help="s to stay after the last line")
    p.add_argument("--garbage", action="store_true", help="a wrong baud rate: random bytes")
    p.add_argument(
        "--wait-go",
        action="store_true",
        help="start when stdin says go (the host has opened the port)",
    )
    p.add_argument("--motion", choices=["uniform", "dance", "six-pose"], default="uniform")
    p.add_argument("--frame", default="ned", help="six-pose: the frame of the procedure")
    p.add_argument("--accel-hal", help="six-pose: the accelerometer's mounting (a mapping)")
    p.add_argument("--mag-hal", help="six-pose: the magnetometer's mounting")
    p.add_argument(
        "--split",
        action="store_true",
        help="each line in two writes 2 ms apart, as a UART delivers it",
    )
    p.add_argument(
        "--log-out",
        help="JSON: the start and each line's send time "
        "(time.monotonic, s; line i waits for t0 + i / rate), "
        "the lines sent when the first packet arrived and every packet (hex)",
    )
    p.add_argument("--script", help="send this file's lines (N: how many, 0 = all)")
    args = p.parse_args()
    if args.wait_go:
        sys.stdin.readline()
    fd = args.fd
    if args.script:
        with open(args.script, newline="") as f:
            script = f.read().splitlines(keepends=True)
        lines = script[: args.n] if args.n else script
    else:
        sim = board_samples(
            args.n, args.seed, args.motion, args.frame, args.accel_hal, args.mag_hal
        )
        lines = [raw_line(a, m) for a, m in zip(sim.accel_g, sim.mag_ut, strict=True)]
    sent_s = []
    packets = []  # every packet received, as hex, in order
    packet_after = None
    received = b""
    period = 1.0 / args.rate
    t0 = time.monotonic()

    def poll(wait):
        nonlocal received, packet_after
        r, _, _ = select.select([fd], [], [], wait)
        if r:
            try:
                received += os.read(fd, 4096)
            except OSError:
                return
        while True:  # every whole packet that has arrived, in order
            k = received.find(bytes((117, 84)))
            if k < 0 or len(received) < k + 68:
                return
            pkt, received = received[k : k + 68], received[k + 68 :]
            packets.append(pkt.hex())
            if packet_after is None:
                packet_after = len(sent_s)
            finish()  # the log so far: a board killed later still tells what it got
            if args.packet_out:
                with open(args.packet_out, "wb") as f:
                    f.write(pkt)
            v, b, w, ok = decode(pkt)
            if ok:
                if args.bad_echo:
                    v = [v[0] + 1.0] + v[1:]
                cal1 = ",".join(f"{x:.4f}" for x in v)
                cal2 = ",".join(f"{x:.5f}" for row in w for x in row)
                echo = f"Cal1:0,0,0,0,0,0,{cal1},{b:.4f}\r\nCal2:{cal2}\r\n"
                send(echo.encode())

    def wait_until(deadline):
        """Read what the host sends until the line's slot: a packet arriving
        must not make the next line early (select returns at once then)."""
        while True:
            poll(max(0.0, deadline - time.monotonic()))
            if time.monotonic() >= deadline:
                return

    rng = np.random.default_rng(args.seed)

    def finish():
        if args.log_out:
            with open(args.log_out, "w") as f:
                json.dump(
                    {
                        "t0_s": t0,
                        "sent_s": sent_s,
                        "packet_after_lines": packet_after,
                        "packets": packets,
                    },
                    f,
                )

    def send(data):
        # the host may have gone (--until-accepted): never block on a full pty
        while data:
            _, w, _ = select.select([], [fd], [], 1.0)
            try:
                if not w:
                    raise OSError("the host stopped reading")
                data = data[os.write(fd, data) :]
            except OSError:
                finish()
                os._exit(0)

    for i, line in enumerate(lines):
        if args.garbage:
            send(bytes(rng.integers(0, 256, len(line), dtype=np.uint8)))
            wait_until(t0 + (i + 1) * period)
            continue
        if args.corrupt and i % args.corrupt == args.corrupt - 1:
            line = line[: len(line) // 2] + ("\r\n" if i % 2 else "\x07#!,@@\r\n")
        data = line.encode()
        if args.split:
            send(data[: len(data) // 2])
            time.sleep(0.002)
            data = data[len(data) // 2 :]
        send(data)
        sent_s.append(time.monotonic())
        wait_until(t0 + (i + 1) * period)
    end = time.monotonic() + args.linger
    while time.monotonic() < end:
        poll(0.02)
    finish()
    os.close(fd)


if __name__ == "__main__":
    sys.exit(main())
