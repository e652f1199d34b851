#!/usr/bin/env python3
"""A PI controller for the tidebench plant emulator, written against docs/wire-format.md only.

It knows nothing of tidebench's Rust code: it parses the SensorSample with struct.unpack of the
documented layout (84 bytes, little-endian, no padding), answers each new sample with a Command
(68 bytes), and joins the way any controller does (docs/hil.md):

  * subscribes to <prefix>/sample, publishes on <prefix>/command with its identity attached
    (the attachment `tidebench-id/1 controller <id>`, docs/hil.md: the plant drops commands
    from any other sender);
  * declares the liveliness token <prefix>/alive/controller once it is subscribed;
  * resets bumplessly on a sample with the `reset` flag (integrator := applied_steps);
  * drops (and counts) frames of the wrong version, kind or length, and repeated/old samples;
  * stops after answering the `final` sample, or when <prefix>/alive/plant disappears.

Usage: python3 pi_controller.py --connect tcp/127.0.0.1:7447 [--prefix tidebench/rig0]
       [--kp 150000] [--ti 7] [--max-rate 20000]
Needs: pip install eclipse-zenoh==1.10.2
"""

import argparse
import json
import math
import struct
import sys
import threading
import time

import zenoh

# docs/wire-format.md, "SensorSample (kind 1, 84 bytes)" and "Command (kind 2, 68 bytes)".
SAMPLE = struct.Struct("<BBHQdQddddddq")  # version kind flags seq t_s sent_ns y sea weir yr dyr dt applied
COMMAND = struct.Struct("<BBHQQQQqddd")  # version kind flags seq answers_seq sent_ns echo_sent_ns target u_unl f_hat dy_hat
assert SAMPLE.size == 84 and COMMAND.size == 68

WIRE_VERSION = 1
KIND_SAMPLE, KIND_COMMAND = 1, 2
SAMPLE_FINAL, SAMPLE_RESET, SAMPLE_INVALID = 0x1, 0x2, 0x4
CMD_SATURATED, CMD_SAMPLE_VALID, CMD_HOLDING = 0x1, 0x2, 0x4


class PI:
    """Positional PI with the integrator as state, a rate limit, rounding to whole steps."""

    def __init__(self, kp, ti, max_rate):
        self.kp, self.ti, self.max_rate = kp, ti, max_rate
        self.x = 0.0
        self.u = 0

    def reset(self, u0):
        self.x = float(u0)
        self.u = int(u0)

    def update(self, y, yr, dt):
        e = yr - y
        raw = self.x + self.kp * e
        step = self.max_rate * dt
        lim = min(max(raw, self.u - step), self.u + step)
        saturated = lim != raw
        if not saturated:  # conditional integration (anti-windup)
            self.x += self.kp * dt / self.ti * e
        self.u = int(round(lim))
        return self.u, raw, saturated


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--connect", default="tcp/127.0.0.1:7447")
    ap.add_argument("--prefix", default="tidebench/rig0")
    ap.add_argument("--kp", type=float, default=150e3, help="steps/cm")
    ap.add_argument("--ti", type=float, default=7.0, help="s")
    ap.add_argument("--max-rate", type=float, default=20000.0, help="steps/s")
    ap.add_argument("--timeout", type=float, default=60.0, help="s without a plant before giving up")
    ap.add_argument("--id", default="controller", help="identity attached to each command")
    a = ap.parse_args()

    # Loopback-only unless told otherwise: explicit endpoint, no multicast, no gossip.
    conf = zenoh.Config.from_json5(json.dumps({
        "mode": "client",
        "connect": {"endpoints": [a.connect]},
        "scouting": {"multicast": {"enabled": False}, "gossip": {"enabled": False}},
    }))
    # The plant may not be listening yet: retry until --timeout.
    give_up = time.monotonic() + a.timeout
    while True:
        try:
            session = zenoh.open(conf)
            break
        except zenoh.ZError as e:
            if time.monotonic() > give_up:
                print(f"pi_controller: cannot connect to {a.connect}: {e}", file=sys.stderr)
                return 4
            time.sleep(0.2)
    pub = session.declare_publisher(
        a.prefix + "/command",
        express=True,
        priority=zenoh.Priority.REAL_TIME,
        congestion_control=zenoh.CongestionControl.BLOCK,
    )
    identity = ("tidebench-id/1 controller " + a.id).encode("ascii")
    pi = PI(a.kp, a.ti, a.max_rate)
    state = {"newest": None, "seq": 0, "answered": 0, "dropped": 0}
    done = threading.Event()
    lock = threading.Lock()

    def on_sample(sample):
        b = bytes(sample.payload.to_bytes())
        if len(b) < 4 or b[0] != WIRE_VERSION or b[1] != KIND_SAMPLE or len(b) != SAMPLE.size:
            state["dropped"] += 1
            print(f"pi_controller: dropped a malformed frame ({len(b)} bytes)", file=sys.stderr)
            return
        (_v, _k, flags, seq, _t, sent_ns, y, _sea, _weir, yr, _dyr, dt, applied) = SAMPLE.unpack(b)
        if not all(math.isfinite(v) for v in (y, yr, dt)) or not (0.0 < dt <= 60.0):
            state["dropped"] += 1
            print(f"pi_controller: dropped sample {seq}: invalid field", file=sys.stderr)
            return
        with lock:
            if flags & SAMPLE_RESET:
                state["newest"] = None
                pi.reset(applied)
            if state["newest"] is not None and seq <= state["newest"]:
                state["dropped"] += 1  # duplicate or old: never answered twice
                return
            state["newest"] = seq
            valid = not flags & SAMPLE_INVALID
            if valid:
                u, raw, sat = pi.update(y, yr, dt)
            else:
                u, raw, sat = pi.u, float(pi.u), False
            cflags = (CMD_SATURATED if sat else 0) | (CMD_SAMPLE_VALID if valid else CMD_HOLDING)
            frame = COMMAND.pack(
                WIRE_VERSION, KIND_COMMAND, cflags,
                state["seq"],          # seq (offset 4)
                seq,                   # answers_seq (12)
                time.monotonic_ns(),   # sent_ns (20)
                sent_ns,               # echo_sent_ns (28)
                u,                     # target_steps (36, i64)
                raw, 0.0, 0.0,         # u_unlimited_steps, f_hat_cm_per_s, dy_hat_cm_per_s
            )
            state["seq"] += 1
            pub.put(frame, attachment=identity)
            state["answered"] += 1
            if flags & SAMPLE_FINAL:
                done.set()

    sub = session.declare_subscriber(a.prefix + "/sample", on_sample)
    seen_plant = threading.Event()

    def on_plant(sample):
        if sample.kind == zenoh.SampleKind.PUT:
            seen_plant.set()
        elif seen_plant.is_set():
            print("pi_controller: the plant is gone", file=sys.stderr)
            done.set()

    live = session.liveliness().declare_subscriber(a.prefix + "/alive/plant", on_plant, history=True)
    token = session.liveliness().declare_token(a.prefix + "/alive/controller")
    print(f"pi_controller: joined {a.connect} on {a.prefix}", file=sys.stderr)
    if not seen_plant.wait(a.timeout):
        print("pi_controller: no plant appeared", file=sys.stderr)
        return 4
    done.wait()
    print(f"pi_controller: answered {state['answered']} samples, dropped {state['dropped']}",
          file=sys.stderr)
    token.undeclare()
    live.undeclare()
    sub.undeclare()
    session.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
