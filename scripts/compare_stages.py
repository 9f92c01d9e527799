#!/usr/bin/env python3
"""Parallax's rectification and point-cloud stages against OpenCV, in one run (issue #18).

Speed: `parallax bench stereo` (its rectify and point_cloud stage medians, --threads T)
against `cv2.remap` of both images (float maps converted once with `cv2.convertMaps` to
CV_16SC2 + interpolation table, INTER_LINEAR) and `cv2.reprojectImageTo3D`, at each size,
with cv2.setNumThreads(T); with one thread both are pinned to the same core, with more both
run on the first T cores. The ratio is the median over
--repeats alternating blocks. Accuracy: `parallax rectify --maps` on a raw MYNT EYE pair
against cv2.remap with the same maps (CV_16SC2): the share of valid pixels within 1 grey level.

  scripts/compare_stages.py [--bin target/release/parallax] [--sizes 320x240,640x480,1241x376]
        [--runs 30] [--repeats 3] [--pin-cpu 1] [--threads 1,2] [--json OUT]
"""
import argparse
import glob
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

import cv2
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DATA = os.environ.get("PARALLAX_DATA", os.path.join(os.path.dirname(ROOT), "shared", "data"))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from compare_opencv import read_pfm  # noqa: E402


def bench(binary, size, runs, threads, cpus):
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "b.json")
        cmd = ["taskset", "-c", ",".join(map(str, sorted(cpus))), binary, "bench", "stereo", "--sizes", size, "--runs", str(runs),
               "--algorithm", "bm", "--threads", str(threads), "--json", out]
        subprocess.run(cmd, check=True, capture_output=True)
        res = json.load(open(out))["results"]
    return {r["stage"]: r["median_ms"] for r in res}


def opencv_times(w, h, runs, threads):
    """Median ms of remapping two w x h images and of reprojectImageTo3D."""
    rng = np.random.default_rng(1)
    img = rng.integers(0, 256, (h, w), dtype=np.uint8)
    ys, xs = np.mgrid[0:h, 0:w].astype(np.float32)
    r2 = ((xs - w / 2) ** 2 + (ys - h / 2) ** 2) / (w * w)
    mx, my = xs * (1 + 0.05 * r2) + 0.7, ys * (1 + 0.05 * r2) - 0.4  # a mild distortion
    m1, m2 = cv2.convertMaps(mx, my, cv2.CV_16SC2)
    disp = rng.uniform(1, 64, (h, w)).astype(np.float32)
    q = np.array([[1, 0, 0, -w / 2], [0, 1, 0, -h / 2], [0, 0, 0, 500.0], [0, 0, 10.0, 0]], np.float32)
    cv2.setNumThreads(threads)

    def med(f):
        f()
        ts = []
        for _ in range(runs):
            t = time.perf_counter()
            f()
            ts.append((time.perf_counter() - t) * 1e3)
        return statistics.median(ts)
    remap = med(lambda: (cv2.remap(img, m1, m2, cv2.INTER_LINEAR), cv2.remap(img, m1, m2, cv2.INTER_LINEAR)))
    cloud = med(lambda: cv2.reprojectImageTo3D(disp, q))
    return remap, cloud


def accuracy(binary):
    base = os.path.join(DATA, "evision_mynteye_s_raw", "shot")
    lefts = sorted(glob.glob(os.path.join(base, "L-raw-*.jpg")))
    if not lefts:
        return None
    left, right = lefts[0], lefts[0].replace("L-raw", "R-raw")
    calib = os.path.join(ROOT, "crates", "parallax-stereo", "calib", "mynteye_s.yml")
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run([binary, "rectify", "--left", left, "--right", right, "--calib", calib, "--maps", "--out", tmp],
                       check=True, capture_output=True)
        out = {}
        for side, raw in (("left", left), ("right", right)):
            mx, my = read_pfm(os.path.join(tmp, f"{side}_map_x.pfm")), read_pfm(os.path.join(tmp, f"{side}_map_y.pfm"))
            src = cv2.imread(raw, cv2.IMREAD_GRAYSCALE)
            h, w = src.shape
            valid = np.isfinite(mx) & np.isfinite(my) & (mx >= 0) & (my >= 0) & (mx <= w - 1) & (my <= h - 1)
            m1, m2 = cv2.convertMaps(np.nan_to_num(mx, nan=-1, posinf=-1), np.nan_to_num(my, nan=-1, posinf=-1), cv2.CV_16SC2)
            ref = cv2.remap(src, m1, m2, cv2.INTER_LINEAR)
            ours = cv2.imread(os.path.join(tmp, f"{side}.png"), cv2.IMREAD_GRAYSCALE)
            d = np.abs(ours.astype(int) - ref.astype(int))[valid]
            out[side] = dict(within_1=float((d <= 1).mean() * 100), equal=float((d == 0).mean() * 100), n=int(valid.sum()))
    return out


def measure(a, threads):
    """One row per size with `threads` threads: one pinned core, or the first `threads`."""
    rows = []
    cpus = {a.pin_cpu} if threads == 1 else set(range(threads))
    os.sched_setaffinity(0, cpus)
    for size in a.sizes.split(","):
        w, h = map(int, size.split("x"))
        px, cv = [], []
        for _ in range(a.repeats):
            px.append(bench(a.bin, size, a.runs, threads, cpus))
            cv.append(opencv_times(w, h, a.runs, threads))
        row = dict(size=size, threads=threads,
                   rectify_ms=statistics.median(p["rectify"] for p in px),
                   remap_ms=statistics.median(c[0] for c in cv),
                   rectify_ratio=statistics.median(p["rectify"] / c[0] for p, c in zip(px, cv)),
                   cloud_ms=statistics.median(p["point_cloud"] for p in px),
                   reproject_ms=statistics.median(c[1] for c in cv),
                   cloud_ratio=statistics.median(p["point_cloud"] / c[1] for p, c in zip(px, cv)),
                   t_stereo_ms=statistics.median(p["stereo"] for p in px) if "stereo" in px[0] else None)
        rows.append(row)
        print(f"{size}, {threads} thread(s): rectify {row['rectify_ms']:.3f} ms vs remap x2 {row['remap_ms']:.3f} ms "
              f"({row['rectify_ratio']:.2f}x); cloud {row['cloud_ms']:.3f} ms vs reprojectImageTo3D "
              f"{row['reproject_ms']:.3f} ms ({row['cloud_ratio']:.2f}x)", file=sys.stderr)
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", default=os.path.join(ROOT, "target", "release", "parallax"))
    ap.add_argument("--sizes", default="320x240,640x480,1241x376")
    ap.add_argument("--runs", type=int, default=30)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--pin-cpu", type=int, default=1)
    ap.add_argument("--threads", default="1", help="thread counts, e.g. 1,2")
    ap.add_argument("--json")
    a = ap.parse_args()
    rows = [row for threads in map(int, a.threads.split(",")) for row in measure(a, threads)]
    acc = accuracy(a.bin)
    print("| size | threads | rectify both (ms) | cv2.remap x2 (ms) | ratio | point cloud, ground frame (ms) | reprojectImageTo3D (ms) | ratio | T_stereo (ms) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['size']} | {r['threads']} | {r['rectify_ms']:.3f} | {r['remap_ms']:.3f} | {r['rectify_ratio']:.2f} | "
              f"{r['cloud_ms']:.3f} | {r['reproject_ms']:.3f} | {r['cloud_ratio']:.2f} | {r['t_stereo_ms']} |")
    if acc:
        for side, v in acc.items():
            print(f"\n{side}: {v['within_1']:.3f} % of {v['n']} valid pixels within 1 grey level of cv2.remap (CV_16SC2), {v['equal']:.3f} % equal")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(dict(rows=rows, accuracy=acc), f, indent=1)


if __name__ == "__main__":
    main()
