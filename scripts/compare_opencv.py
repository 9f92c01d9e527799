#!/usr/bin/env python3
"""Parallax block matcher vs OpenCV StereoBM on every ground-truth pair in shared/data.

Both get the same grey images (converted once with OpenCV), window, disparity range,
prefilter, texture / uniqueness / left-right / speckle settings. Both maps are scored
with shared/tools/eval_disparity.py (bad-2.0 all and est). Both are timed in the same
run: --repeats alternating blocks per matcher, each the median of --runs calls of the
disparity stage; the table gives the median block time, and the verdict is the median of
the ratios of adjacent blocks (a burst of load on the shared machine hits a block pair, not
one side). The 1-thread runs of both are pinned to one core (--pin-cpu). Parallax:
`compute_into`, timed
inside the example binary; OpenCV: `StereoBM.compute`), with 1 and 2 threads
(cv2.setNumThreads). Prints markdown tables.

  scripts/compare_opencv.py [--bin target/release/examples/match_pair] [--runs 11] [--repeats 5]
        [--window 9] [--uniqueness 15] [--texture 10] [--speckle-size 100]
        [--speckle-range 2] [--lr-max-diff 1] [--lr-check full|claims] [--prefilter xsobel] [--cap 31]
        [--only SUBSTRING] [--no-time] [--subpixel-study] [--json OUT.json]

Build first: cargo build --release -p parallax-matcher --examples
"""
import argparse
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
EVAL = os.path.join(os.path.dirname(DATA), "tools", "eval_disparity.py")
PREFILTER_CV = {"xsobel": cv2.STEREO_BM_PREFILTER_XSOBEL, "normalized": cv2.STEREO_BM_PREFILTER_NORMALIZED_RESPONSE}
CV_DISP_SCALE = 16  # StereoBM fixed point: 1/16 px; its speckleRange is in these units


def pairs():
    """(name, left, right, gt, gt_scale or None, num_disparities)."""
    out = []
    m = os.path.join(DATA, "middlebury2001")
    out.append(("mb2001/tsukuba", f"{m}/tsukuba/im3.png", f"{m}/tsukuba/im4.png", f"{m}/tsukuba/disp3.pgm", 16, 16))
    out.append(("mb2001/venus", f"{m}/venus/im2.png", f"{m}/venus/im6.png", f"{m}/venus/disp2.pgm", 8, 32))
    m = os.path.join(DATA, "middlebury2003")
    for s in ("cones", "teddy"):
        out.append((f"mb2003/{s}", f"{m}/{s}/im2.png", f"{m}/{s}/im6.png", f"{m}/{s}/disp2.png", 4, 64))
    for d, tag, scale, nd in (("middlebury2005_thirdsize", "mb2005t", 3, 80), ("middlebury2006_thirdsize", "mb2006t", 3, 80),
                              ("middlebury2005_2006_halfsize", "mb0506h", 2, 128)):
        base = os.path.join(DATA, d)
        for s in sorted(os.listdir(base)):
            p = os.path.join(base, s)
            out.append((f"{tag}/{s}", f"{p}/view1.png", f"{p}/view5.png", f"{p}/disp1.png", scale, nd))
    base = os.path.join(DATA, "eth3d_two_view_training")
    for s in sorted(os.listdir(os.path.join(base, "two_view_training"))):
        p = os.path.join(base, "two_view_training", s)
        out.append((f"eth3d/{s}", f"{p}/im0.png", f"{p}/im1.png", os.path.join(base, "two_view_training_gt", s, "disp0GT.pfm"), None, 64))
    k = os.path.join(DATA, "kitti2012_000070")
    for g in ("disp_noc", "disp_occ"):
        out.append((f"kitti2012/000070 {g[5:]}", f"{k}/image_0/000070_10.png", f"{k}/image_1/000070_10.png", f"{k}/{g}/000070_10.png", None, 128))
    k = os.path.join(DATA, "kitti2015_3frames")
    for f in ("000045", "000062", "000146"):
        out.append((f"kitti2015/{f}", f"{k}/leftimage/{f}_10.png", f"{k}/rightimage/{f}_10.png", f"{k}/dispnoc0/{f}_10.png", None, 96))
    return out


def write_pfm(path, a):
    with open(path, "wb") as f:
        f.write(b"Pf\n%d %d\n-1\n" % (a.shape[1], a.shape[0]))
        f.write(np.ascontiguousarray(a[::-1]).astype("<f4").tobytes())


def read_pfm(path):
    with open(path, "rb") as f:
        f.readline()
        w, h = map(int, f.readline().split())
        f.readline()
        return np.frombuffer(f.read(), "<f4").reshape(h, w)[::-1].copy()


def evaluate(est, gt, scale):
    cmd = [sys.executable, EVAL, est, gt] + (["--gt-scale", str(scale)] if scale else [])
    return json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)


def load_gt(gt, scale):
    if gt.endswith(".pfm"):
        d = read_pfm(gt).astype(np.float32)
        d[~np.isfinite(d)] = np.nan
        return d
    raw = cv2.imread(gt, cv2.IMREAD_UNCHANGED)
    if raw.ndim == 3:
        raw = raw[..., 0]
    d = raw.astype(np.float32) / (scale or 256.0)
    d[raw == 0] = np.nan
    return d


def opencv_bm(a, nd):
    bm = cv2.StereoBM_create(numDisparities=nd, blockSize=a.window)
    bm.setPreFilterType(PREFILTER_CV[a.prefilter])
    bm.setPreFilterSize(a.prefilter_size)
    bm.setPreFilterCap(a.cap)
    bm.setTextureThreshold(a.texture)
    bm.setUniquenessRatio(a.uniqueness)
    bm.setSpeckleWindowSize(a.speckle_size)
    bm.setSpeckleRange(int(round(a.speckle_range * CV_DISP_SCALE)))
    bm.setDisp12MaxDiff(a.lr_max_diff)
    bm.setMinDisparity(0)
    return bm


def pinned(cpus):
    """Context: this process (and the children it starts) on `cpus` only, if given."""
    class Pin:
        def __enter__(self):
            self.before = os.sched_getaffinity(0)
            if cpus:
                os.sched_setaffinity(0, cpus)

        def __exit__(self, *exc):
            os.sched_setaffinity(0, self.before)
    return Pin()


def parallax_cmd(a, left, right, out, nd, threads, runs, extra=()):
    cmd = [a.bin, left, right, out, "--window", str(a.window), "--disparity_range", str(nd),
           "--threads", str(threads), "--prefilter", a.prefilter, "--prefilter_size", str(a.prefilter_size),
           "--prefilter_cap", str(a.cap), "--texture_threshold", str(a.texture),
           "--uniqueness_ratio", str(a.uniqueness), "--speckle_size", str(a.speckle_size),
           "--speckle_range", str(a.speckle_range), "--lr_max_diff", str(a.lr_max_diff),
           "--lr_check", a.lr_check] + list(extra)
    if runs:
        cmd += ["--runs", str(runs)]
    r = subprocess.run(cmd, check=True, capture_output=True, text=True)
    return json.loads(r.stdout) if runs else None


def time_opencv(bm, l, r, threads, runs):
    cv2.setNumThreads(threads)
    bm.compute(l, r)
    ts = []
    for _ in range(runs):
        t = time.perf_counter()
        bm.compute(l, r)
        ts.append((time.perf_counter() - t) * 1e3)
    return statistics.median(ts)


def subpixel_study(a, items, tmp):
    """Signed error histogram (1/8 px bins) of pixels within 1 px of GT, both interpolations."""
    edges = np.arange(-1.0, 1.0001, 0.125)
    rows = {}
    for kind in ("parabola", "equiangular"):
        errs = []
        for name, l, r, gt, scale, nd in items:
            if name.startswith("mb2001/tsukuba"):
                continue  # integer GT: says nothing about sub-pixel accuracy
            out = os.path.join(tmp, "sub.pfm")
            parallax_cmd(a, l, r, out, nd, 1, 0, ["--subpixel", kind])
            e = read_pfm(out) - load_gt(gt, scale)
            e = e[np.isfinite(e) & (np.abs(e) <= 1.0)]
            errs.append(e)
        e = np.concatenate(errs)
        hist, _ = np.histogram(e, bins=edges)
        rows[kind] = dict(hist=(100.0 * hist / e.size).round(2).tolist(), mean=float(e.mean()),
                          mae=float(np.abs(e).mean()), rmse=float(np.sqrt((e ** 2).mean())), n=int(e.size))
    print("\n### Sub-pixel error (est - GT, pixels within 1 px; % per 1/8-px bin; tsukuba excluded)\n")
    print("| bin (px) | " + " | ".join(rows) + " |\n|---|---|---|")
    for i in range(len(edges) - 1):
        print(f"| [{edges[i]:+.3f}, {edges[i+1]:+.3f}) | " + " | ".join(f"{rows[k]['hist'][i]:.2f}" for k in rows) + " |")
    for m in ("mean", "mae", "rmse"):
        print(f"| {m} (px) | " + " | ".join(f"{rows[k][m]:+.4f}" for k in rows) + " |")
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", default=os.path.join(ROOT, "target", "release", "examples", "match_pair"))
    ap.add_argument("--runs", type=int, default=11)
    ap.add_argument("--pin-cpu", type=int, default=1,
                    help="core that both matchers' 1-thread runs are pinned to (-1: none)")
    ap.add_argument("--repeats", type=int, default=5,
                    help="alternating blocks of --runs calls per matcher; the median of the block medians is reported")
    ap.add_argument("--window", type=int, default=9)
    ap.add_argument("--prefilter", default="xsobel", choices=sorted(PREFILTER_CV))
    ap.add_argument("--prefilter-size", type=int, default=9)
    ap.add_argument("--cap", type=int, default=31)
    ap.add_argument("--texture", type=int, default=10)
    ap.add_argument("--uniqueness", type=int, default=15)
    ap.add_argument("--speckle-size", type=int, default=100)
    ap.add_argument("--speckle-range", type=float, default=2.0, help="pixels (OpenCV gets x16)")
    ap.add_argument("--lr-max-diff", type=int, default=1)
    ap.add_argument("--lr-check", default="full", choices=("full", "claims"),
                    help="Parallax only: full (SVS, default) or claims (OpenCV's test)")
    ap.add_argument("--only", default="")
    ap.add_argument("--no-time", action="store_true")
    ap.add_argument("--subpixel-study", action="store_true")
    ap.add_argument("--json")
    a = ap.parse_args()
    if not os.path.exists(a.bin):
        sys.exit(f"{a.bin} not found: cargo build --release -p parallax-matcher --examples")
    items = [p for p in pairs() if a.only in p[0]]
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        gitems = []
        for name, l, r, gt, scale, nd in items:
            gl, gr = cv2.imread(l, cv2.IMREAD_GRAYSCALE), cv2.imread(r, cv2.IMREAD_GRAYSCALE)
            tag = name.replace("/", "_").replace(" ", "_")
            pl, pr = os.path.join(tmp, tag + "_l.png"), os.path.join(tmp, tag + "_r.png")
            cv2.imwrite(pl, gl)
            cv2.imwrite(pr, gr)
            gitems.append((name, pl, pr, gt, scale, nd))
            bm = opencv_bm(a, nd)
            cv2.setNumThreads(1)
            d = bm.compute(gl, gr).astype(np.float32) / CV_DISP_SCALE
            d[d < 0] = np.inf  # StereoBM marks invalid as (minDisparity - 1)
            ocv = os.path.join(tmp, tag + "_cv.pfm")
            write_pfm(ocv, d)
            par = os.path.join(tmp, tag + "_px.pfm")
            parallax_cmd(a, pl, pr, par, nd, 1, 0)
            row = dict(name=name, width=gl.shape[1], height=gl.shape[0], ndisp=nd,
                       px=evaluate(par, gt, scale), cv=evaluate(ocv, gt, scale))
            if not a.no_time:
                # --repeats blocks of --runs calls, the two matchers alternating block by
                # block: a burst of load on the shared machine hits one block, not one side
                for t in (1, 2):
                    px, cv = [], []
                    # 1 thread: both on the same core (the VM's cores are not equally loaded)
                    cpus = {a.pin_cpu} if t == 1 and a.pin_cpu in os.sched_getaffinity(0) else None
                    for _ in range(max(a.repeats, 1)):
                        with pinned(cpus):
                            px.append(parallax_cmd(a, pl, pr, par, nd, t, a.runs)["median_ms"])
                            cv.append(time_opencv(bm, gl, gr, t, a.runs))
                    row[f"px_ms_{t}"] = statistics.median(px)
                    row[f"cv_ms_{t}"] = statistics.median(cv)
                    # the verdict: each Parallax block against the StereoBM block next to it
                    row[f"ratio_{t}"] = statistics.median(p / c for p, c in zip(px, cv))
            results.append(row)
            print(f"{name}: px {row['px']['bad2_all']:.2f}/{row['px']['bad2_est']:.2f} "
                  f"cv {row['cv']['bad2_all']:.2f}/{row['cv']['bad2_est']:.2f}", file=sys.stderr)
        print_tables(a, results)
        sub = subpixel_study(a, gitems, tmp) if a.subpixel_study else None
    if a.json:
        with open(a.json, "w") as f:
            json.dump(dict(args=vars(a), results=results, subpixel=sub), f, indent=1)


def ratio(r, t):
    """Parallax / StereoBM time with t threads: the median over adjacent block pairs."""
    return r.get(f"ratio_{t}", r[f"px_ms_{t}"] / r[f"cv_ms_{t}"])


def print_tables(a, results):
    print(f"\nSettings: window {a.window}, prefilter {a.prefilter} (cap {a.cap}, size {a.prefilter_size}), "
          f"texture {a.texture}, uniqueness {a.uniqueness}%, LR max diff {a.lr_max_diff} px (Parallax check: {a.lr_check}), "
          f"speckle {a.speckle_size} px / {a.speckle_range} px; min disparity 0.\n")
    print("| pair | size | ndisp | bad-2 all Parallax | bad-2 all StereoBM | bad-2 est Parallax | bad-2 est StereoBM | density P / BM (%) |")
    print("|---|---|---|---|---|---|---|---|")
    wins = 0
    for r in results:
        p, c = r["px"], r["cv"]
        ok = p["bad2_all"] <= c["bad2_all"] and p["bad2_est"] <= c["bad2_est"]
        wins += ok
        mark = "" if ok else " **(worse)**"
        print(f"| {r['name']}{mark} | {r['width']}x{r['height']} | {r['ndisp']} | {p['bad2_all']:.2f} | {c['bad2_all']:.2f} | "
              f"{p['bad2_est']:.2f} | {c['bad2_est']:.2f} | {p['density']:.1f} / {c['density']:.1f} |")
    n = len(results)
    mean = lambda k, s: sum(r[k][s] for r in results) / max(n, 1)
    print(f"| **mean of {n}** | | | {mean('px', 'bad2_all'):.2f} | {mean('cv', 'bad2_all'):.2f} | "
          f"{mean('px', 'bad2_est'):.2f} | {mean('cv', 'bad2_est'):.2f} | {mean('px', 'density'):.1f} / {mean('cv', 'density'):.1f} |")
    print(f"\nParallax no worse on both metrics: {wins} of {n} pairs.")
    if results and "px_ms_1" in results[0]:
        print("\n| pair | Parallax 1 thr (ms) | StereoBM 1 thr (ms) | ratio 1 thr | Parallax 2 thr (ms) | StereoBM 2 thr (ms) | ratio 2 thr | Parallax G pd/s (1 thr) | StereoBM G pd/s (1 thr) |")
        print("|---|---|---|---|---|---|---|---|---|")
        faster = 0
        for r in results:
            pd = r["width"] * r["height"] * r["ndisp"] / 1e9
            ok = ratio(r, 1) <= 1.0 and ratio(r, 2) <= 1.0
            faster += ok
            print(f"| {r['name']}{'' if ok else ' **(slower)**'} | {r['px_ms_1']:.2f} | {r['cv_ms_1']:.2f} | {ratio(r, 1):.2f} | "
                  f"{r['px_ms_2']:.2f} | {r['cv_ms_2']:.2f} | {ratio(r, 2):.2f} | {pd / r['px_ms_1'] * 1e3:.2f} | {pd / r['cv_ms_1'] * 1e3:.2f} |")
        print(f"\nParallax no slower with 1 and 2 threads: {faster} of {n} pairs.")
        for t in (1, 2):
            ratios = [ratio(r, t) for r in results]
            ok_t = sum(q <= 1.0 for q in ratios)
            print(f"{t} thread(s): no slower on {ok_t} of {n} pairs; time ratio Parallax / StereoBM "
                  f"median {statistics.median(ratios):.2f} (min {min(ratios):.2f}, max {max(ratios):.2f}).")


if __name__ == "__main__":
    main()
