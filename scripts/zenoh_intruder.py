#!/usr/bin/env python3
"""A Zenoh peer with no credentials that attacks `parallax distributed` (issue #20).

Used by crates/parallax-cli/tests/secure_cluster.rs, against the same run with and without
`--tls`. It connects to host 1's endpoint (both tls/ and tcp/ of the address given, with no
certificate and no CA) and, for --seconds or until --stop-file appears:

  (a) subscribes to PREFIX/pair/* and counts the pairs it reads;
  (b) answers every pair it reads with forged bands (every assigned worker's rows, all 3.0 px)
      on the worker's own band key, and once more on a wrong key (the body naming worker K on
      PREFIX/band/<K+1000>); blindly, it also sends forged bands for frames 0..31 every 0.2 s;
  (c) declares a liveliness token PREFIX/worker/<--rogue-id> and answers probes to that id,
      to be taken as a worker (and forges its band when assigned one).

It writes what it saw as JSON to --out: pairs_read, forged_bands_sent, probes_answered,
assigned_to_rogue (pairs that assigned rows to the rogue id), session_opened (whether a Zenoh
session was opened at all: a peer opens one even when no link comes up) and errors. Start it
before host 1: it retries its links every 0.1-0.2 s. The wire format is the one documented in
crates/parallax-transport/src/wire.rs (magic PLXS, version 2, CRC-32 trailer).

Needs the PyPI package eclipse-zenoh (the version matching the Rust zenoh, 1.10.x).
"""

import argparse
import json
import os
import struct
import sys
import threading
import time
import zlib

MAGIC = b"PLXS"
VERSION = 2
KIND_PAIR, KIND_BAND, KIND_PROBE, KIND_PROBE_REPLY = 1, 2, 3, 4


def message(kind, frame_id, body):
    head = MAGIC + struct.pack("<HBBQI", VERSION, kind, 0, frame_id, len(body))
    m = head + body
    return m + struct.pack("<I", zlib.crc32(m) & 0xFFFFFFFF)


def parse(data):
    """(kind, frame_id, body) of a well-formed message, else None."""
    if len(data) < 24 or data[:4] != MAGIC:
        return None
    version, kind, _r, frame_id, blen = struct.unpack_from("<HBBQI", data, 4)
    if version != VERSION or len(data) != 24 + blen:
        return None
    if zlib.crc32(data[: 20 + blen]) & 0xFFFFFFFF != struct.unpack_from("<I", data, 20 + blen)[0]:
        return None
    return kind, frame_id, data[20 : 20 + blen]


def pair_assignments(body):
    """(width, [(worker, first, end)]) of a pair body."""
    width, _height, plen = struct.unpack_from("<III", body, 0)
    off = 12 + plen
    (count,) = struct.unpack_from("<H", body, off)
    off += 2
    out = []
    for _ in range(count):
        w, first, end = struct.unpack_from("<QII", body, off)
        off += 16
        out.append((w, first, end))
    return width, out


def band(frame_id, worker, first, end, width, value=3.0):
    rows = max(end - first, 0)
    head = struct.pack("<QIII", worker, first, end, width) + bytes([0, 0, 0, 0]) + struct.pack("<I", 0)
    return message(KIND_BAND, frame_id, head + struct.pack("<f", value) * (width * rows))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--address", required=True, help="host 1's ADDR:PORT")
    ap.add_argument("--prefix", default="parallax/stereo")
    ap.add_argument("--rogue-id", type=int, default=0)
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--stop-file", help="stop as soon as this file exists")
    ap.add_argument("--ready-file", help="touched once the session is open and declared")
    ap.add_argument("--out", required=True)
    a = ap.parse_args()

    try:
        import zenoh
    except ImportError:
        print("zenoh_intruder.py: the Python package eclipse-zenoh is missing", file=sys.stderr)
        return 3

    stats = {
        "pairs_read": 0,
        "forged_bands_sent": 0,
        "probes_answered": 0,
        "assigned_to_rogue": 0,
        "session_opened": False,
        "errors": [],
    }
    lock = threading.Lock()
    p = a.prefix.rstrip("/")
    conf = zenoh.Config()
    conf.insert_json5("mode", '"peer"')
    # no certificate, no CA: what a stranger on the network has
    endpoints = [f"tls/{a.address}", f"tcp/{a.address}"]
    conf.insert_json5("connect/endpoints", json.dumps(endpoints))
    conf.insert_json5("listen/endpoints", "[]")
    conf.insert_json5("scouting/multicast/enabled", "false")
    # retry soon and often: host 1 may not listen yet
    conf.insert_json5(
        "connect/retry",
        '{"period_init_ms": 100, "period_max_ms": 200, "period_increase_factor": 1.5}',
    )
    try:
        session = zenoh.open(conf)
    except Exception as e:  # refused at open: nothing reached
        stats["errors"].append(f"open: {e}")
        write(a.out, stats)
        return 0
    stats["session_opened"] = True

    def put(key, payload):
        try:
            session.put(key, payload)
        except Exception as e:
            with lock:
                stats["errors"].append(f"put {key}: {e}")

    def on_pair(sample):
        data = bytes(sample.payload.to_bytes())
        m = parse(data)
        with lock:
            stats["pairs_read"] += 1
        if m is None or m[0] != KIND_PAIR:
            return
        _kind, frame_id, body = m
        try:
            width, assignments = pair_assignments(body)
        except struct.error:
            return
        for worker, first, end in assignments:
            forged = band(frame_id, worker, first, end, width)
            put(f"{p}/band/{worker}", forged)
            put(f"{p}/band/{worker + 1000}", forged)
            with lock:
                stats["forged_bands_sent"] += 2
                if worker == a.rogue_id:
                    stats["assigned_to_rogue"] += 1

    def on_probe(sample):
        data = bytes(sample.payload.to_bytes())
        m = parse(data)
        if m is None or m[0] != KIND_PROBE:
            return
        put(f"{p}/probe_reply/{a.rogue_id}", message(KIND_PROBE_REPLY, m[1], m[2]))
        with lock:
            stats["probes_answered"] += 1

    subs = [
        session.declare_subscriber(f"{p}/pair/*", on_pair),
        session.declare_subscriber(f"{p}/probe/{a.rogue_id}", on_probe),
    ]
    token = session.liveliness().declare_token(f"{p}/worker/{a.rogue_id}")
    if a.ready_file:
        open(a.ready_file, "w").close()
    until = time.monotonic() + a.seconds
    while time.monotonic() < until:
        if a.stop_file and os.path.exists(a.stop_file):
            break
        # blind forgeries: plausible frames and rows, no pair needed
        for frame_id in range(32):
            for worker in (1, 2):
                put(f"{p}/band/{worker}", band(frame_id, worker, 0, 1, 8))
        with lock:
            stats["forged_bands_sent"] += 64
        time.sleep(0.2)
    token.undeclare()
    for s in subs:
        s.undeclare()
    session.close()
    write(a.out, stats)
    return 0


def write(path, stats):
    tmp = f"{path}.tmp{os.getpid()}"
    with open(tmp, "w") as f:
        json.dump(stats, f)
    os.replace(tmp, path)


if __name__ == "__main__":
    sys.exit(main())
