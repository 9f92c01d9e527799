#!/usr/bin/env python3
"""Where the CPU of a 1 MB Zenoh message goes, over plain TCP and over TLS (issue #20).

Runs `parallax bench net` on loopback (its own echo process) once per transport and round,
alternating plain / TLS, each under `perf record` (all threads of both processes), and
prints per transport:
- the one-way latency median of each round (bench net's own figure, round trip / 2);
- CPU time per one-way message by thread (Zenoh's tx-*, rx-* runtimes, the app thread,
  the rest), and by what it did (AES-GCM, user-space copies, kernel copies, malloc/free,
  the rest), from perf samples: samples / frequency / messages (every round trip is two
  messages; warm-up round trips are counted, connection set-up is not, so this slightly
  overstates);
- the receiving thread's CPU per message beside plain's latency: one TLS stream is
  decrypted in order by one rx task, so that thread's serial CPU is a floor under TLS's
  latency.

  scripts/tls_profile.py [--bin target/release/parallax] [--tls DIR] [--runs 200]
        [--warmup 2] [--rounds 2] [--freq 4000] [--size 1000000] [--json OUT]

--tls defaults to a fresh `parallax keys` folder in a temporary directory. Needs `perf`.
"""
import argparse
import collections
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# (name, pattern over perf's symbol names), first match wins
CATEGORIES = (
    ("AES-GCM (ring)", re.compile(r"aes_gcm|gcm_ghash|aes_hw_|aesni")),
    ("user copies (memmove)", re.compile(r"^__mem(move|cpy)")),
    ("kernel copies", re.compile(r"^_?copy_(to|from)_iter$|^copy_(user|mc)_")),
    ("malloc / free", re.compile(r"^(_int_|c|__libc_)?(malloc|free|realloc)(@.*)?$|^__rust_(alloc|dealloc|realloc)$")),
)


def thread_class(comm):
    for prefix in ("tx-", "rx-"):
        if comm.startswith(prefix):
            return prefix[:-1]
    return "app" if comm == "parallax" else "other"


def category(sym):
    for name, pattern in CATEGORIES:
        if pattern.search(sym):
            return name
    return "rest"


def profile(a, transport, tmp, tag):
    data = os.path.join(tmp, f"{tag}.perf")
    out = os.path.join(tmp, f"{tag}.json")
    cmd = ["perf", "record", "-q", "-F", str(a.freq), "-o", data, "--", a.bin, "bench", "net",
           "--sizes", str(a.size), "--runs", str(a.runs), "--warmup", str(a.warmup), "--json", out]
    cmd += ["--tls", a.tls, "--transport", "zenoh-tls"] if transport == "tls" else ["--transport", "zenoh"]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed ({r.returncode}):\n{r.stderr.strip()}")
    res = json.load(open(out))
    res = res[0] if isinstance(res, list) else res
    latency = res["results"][0]["median_us"]
    script = subprocess.run(["perf", "script", "-i", data, "-F", "comm,ip,sym"], capture_output=True, text=True)
    by_thread, by_cat, rx_cat = collections.Counter(), collections.Counter(), collections.Counter()
    for line in script.stdout.splitlines():
        parts = line.split(None, 2)  # comm, ip, symbol
        if not parts:
            continue
        comm, sym = parts[0], (parts[2] if len(parts) > 2 else "")
        t, c = thread_class(comm), category(sym)
        by_thread[t] += 1
        by_cat[c] += 1
        if t == "rx":
            rx_cat[c] += 1
    messages = 2 * (a.runs + a.warmup)
    us = 1e6 / a.freq / messages
    return latency, {k: v * us for k, v in by_thread.items()}, {k: v * us for k, v in by_cat.items()}, \
        {k: v * us for k, v in rx_cat.items()}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", default=os.path.join(ROOT, "target", "release", "parallax"))
    ap.add_argument("--tls")
    ap.add_argument("--runs", type=int, default=200)
    ap.add_argument("--warmup", type=int, default=2, help="round trips bench net discards first (counted in the CPU per message)")
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--freq", type=int, default=4000)
    ap.add_argument("--size", type=int, default=1000000)
    ap.add_argument("--json")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        if not a.tls:
            a.tls = os.path.join(tmp, "keys")
            subprocess.run([a.bin, "keys", "--out", a.tls, "--workers", "1"], check=True, capture_output=True)
        runs = {"plain": [], "tls": []}
        for k in range(a.rounds):
            for t in ("plain", "tls"):
                runs[t].append(profile(a, t, tmp, f"{t}{k}"))
    load = os.getloadavg()[0]
    print(f"## {a.size} B one-way over Zenoh on loopback, {a.runs} round trips per run, {a.rounds} rounds, "
          f"perf at {a.freq} Hz (load average {load:.2f}; made by scripts/tls_profile.py)\n")
    print("| | " + " | ".join(("plain TCP", "TLS")) + " |")
    print("|---|---|---|")
    lat = {t: [r[0] for r in runs[t]] for t in runs}
    print("| latency median per round (µs) | " + " | ".join(", ".join(f"{x:.0f}" for x in lat[t]) for t in ("plain", "tls")) + " |")
    ratios = [tl / pl for pl, tl in zip(lat["plain"], lat["tls"])]
    print("| TLS / plain, per round | | " + ", ".join(f"{x:.2f}" for x in ratios) + " |")

    def mean_of(t, idx, key):
        return statistics.mean(r[idx].get(key, 0.0) for r in runs[t])

    for key in ("tx", "rx", "app", "other"):
        print(f"| CPU per message, {key} threads (µs) | " + " | ".join(f"{mean_of(t, 1, key):.0f}" for t in ("plain", "tls")) + " |")
    tot = {t: statistics.mean(sum(r[1].values()) for r in runs[t]) for t in runs}
    print("| CPU per message, all threads (µs) | " + " | ".join(f"{tot[t]:.0f}" for t in ("plain", "tls")) + " |")
    for name, _ in CATEGORIES + (("rest", ()),):
        print(f"| of which {name} (µs) | " + " | ".join(f"{mean_of(t, 2, name):.0f}" for t in ("plain", "tls")) + " |")
    for name, _ in CATEGORIES + (("rest", ()),):
        print(f"| rx threads: {name} (µs) | " + " | ".join(f"{mean_of(t, 3, name):.0f}" for t in ("plain", "tls")) + " |")
    rx_tls = mean_of("tls", 1, "rx")
    plain_lat = statistics.median(lat["plain"])
    print(f"\nTLS rx-thread CPU per message {rx_tls:.0f} µs: a floor under TLS's one-way latency (one thread "
          f"decrypts the stream in order); plain's median latency {plain_lat:.0f} µs, 1.3x of it "
          f"{1.3 * plain_lat:.0f} µs.")
    if a.json:
        tmp_path = a.json + ".tmp"
        with open(tmp_path, "w") as f:
            json.dump({"load_average": load, "runs": runs, "ratios": ratios}, f, indent=1)
        os.replace(tmp_path, a.json)


if __name__ == "__main__":
    main()
