#!/usr/bin/env python3
"""Parallax semi-global matcher vs OpenCV StereoSGBM on every ground-truth pair in shared/data.

The same 53 pairs as compare_opencv.py (its pairs() list, imported). Both matchers get the
same grey images (converted once with OpenCV) and the same disparity range [0, N), N a
multiple of 16. OpenCV runs with the issue's peer settings (scripts/sgbm_pair.py: blockSize 5,
P1 200, P2 800, preFilterCap 63, uniqueness 10, speckle 100 px / 32 px, disp12MaxDiff 1).
Parallax runs `match_pair --algorithm sgm` with its SGM defaults; --p1 --p2 --mode
--uniqueness --disp12 --speckle-size --speckle-range (and anything in --extra) override
them, for Parallax only.

Accuracy: Parallax SGM vs MODE_SGBM, both scored with shared/tools/eval_disparity.py
(bad-2.0 all, bad-2.0 est, density). For the KITTI pairs also D1: a pixel with ground truth
is bad when |est - gt| > 3 px AND |est - gt| > 5 % of gt; D1-all counts a missing estimate
as bad (no background interpolation, unlike the KITTI devkit), D1-est scores estimated
pixels only; computed here with numpy from the PFMs and the GT PNGs (value / 256, 0 = none).

Speed: Parallax SGM (`compute_into`, timed inside match_pair) vs MODE_SGBM_3WAY (the speed
peer; `StereoSGBM.compute`), with 1 and 2 threads (cv2.setNumThreads); MODE_SGBM (single
threaded in OpenCV) for reference at 1 thread. --repeats alternating blocks of --runs calls
per matcher, the 1-thread blocks all pinned to one core (--pin-cpu); the table gives the
median block time and the verdict is the median over repeats of the ratio of adjacent blocks
(as in compare_opencv.py). G pd/s = width * height * N / time. Prints markdown tables.

  scripts/compare_sgbm.py [--bin target/release/examples/match_pair] [--baseline-bin OLD] [--runs 7] [--repeats 5]
        [--p1 N] [--p2 N] [--mode paths8|paths5] [--uniqueness N] [--disp12 N]
        [--speckle-size N] [--speckle-range PX] [--extra "--key value ..."]
        [--only SUBSTRING] [--no-time] [--opencv-only] [--json OUT.json]
        [--noise-study [--noise-sigmas 6,12] [--noise-seeds 1,2,3] [--no-pairs]]

--noise-study renders rock fields with `parallax render` (--cli) at each sensor noise sigma
(grey levels) and seed, and scores Parallax SGM and MODE_SGBM on them (disparity range:
calib.txt's ndisp rounded up to 16). --opencv-only runs the OpenCV side alone (no match_pair).

Build first: cargo build --release -p parallax-matcher --examples (and -p parallax-cli for
--noise-study).
"""
import argparse
import json
import os
import shlex
import statistics
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import cv2  # noqa: E402
import numpy as np  # noqa: E402

from compare_opencv import ROOT, evaluate, load_gt, pairs, pinned, read_pfm, time_opencv, write_pfm  # noqa: E402
import sgbm_pair  # noqa: E402

# compare_sgbm option -> match_pair key (Parallax only)
SGM_FLAGS = (("p1", "p1", int), ("p2", "p2", int), ("mode", "mode", str), ("uniqueness", "uniqueness_ratio", int),
             ("disp12", "disp12_max_diff", int), ("speckle_size", "speckle_window_size", int),
             ("speckle_range", "speckle_range", float))


def sgm_overrides(a):
    out = []
    for opt, key, _ in SGM_FLAGS:
        v = getattr(a, opt)
        if v is not None:
            out += [f"--{key}", str(v)]
    return out + shlex.split(a.extra)


def parallax_sgm(a, left, right, out, nd, threads, runs=0, binary=None):
    cmd = [binary or a.bin, left, right, out, "--algorithm", "sgm", "--disparity_range", str(nd), "--min_disparity", "0",
           "--threads", str(threads)] + sgm_overrides(a)
    if runs:
        cmd += ["--runs", str(runs)]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"match_pair failed ({r.returncode}): {shlex.join(cmd)}\n{r.stderr.strip()}")
    return json.loads(r.stdout.strip().splitlines()[-1]) if runs else None


def opencv_sgbm(path, l, r, nd, mode="sgbm"):
    cv2.setNumThreads(1)
    sgbm_pair.write_pfm(path, sgbm_pair.to_pixels(sgbm_pair.create(nd, mode).compute(l, r)))


def d1(est_path, gt, scale):
    """KITTI D1 (percent): bad when |e| > 3 px and |e| > 5 % of gt; all: missing = bad."""
    g = load_gt(gt, scale)
    e = read_pfm(est_path)
    valid = np.isfinite(g)
    has = valid & np.isfinite(e)
    err = np.abs(e - g)
    bad = has & (err > 3.0) & (err > 0.05 * g)
    n, k = int(valid.sum()), int(has.sum())
    return dict(d1_all=100.0 * (bad.sum() + n - k) / n, d1_est=100.0 * bad.sum() / max(k, 1))


def grey_copies(tmp, tag, l, r):
    gl, gr = sgbm_pair.grey(l), sgbm_pair.grey(r)
    pl, pr = os.path.join(tmp, tag + "_l.png"), os.path.join(tmp, tag + "_r.png")
    cv2.imwrite(pl, gl)
    cv2.imwrite(pr, gr)
    return gl, gr, pl, pr


def time_pair(a, row, gl, gr, pl, pr, nd, tmp):
    par = os.path.join(tmp, "timing.pfm")
    three, ref = sgbm_pair.create(nd, "3way"), sgbm_pair.create(nd, "sgbm")
    for t in (1, 2):
        px, c3, cs, base = [], [], [], []
        cpus = {a.pin_cpu} if t == 1 and a.pin_cpu in os.sched_getaffinity(0) else None
        for rep in range(max(a.repeats, 1)):
            with pinned(cpus):
                if not a.opencv_only:
                    # the baseline first on every other repeat: no fixed-order bias
                    if a.baseline_bin and rep % 2 == 1:
                        base.append(parallax_sgm(a, pl, pr, par, nd, t, a.runs, a.baseline_bin)["median_ms"])
                    px.append(parallax_sgm(a, pl, pr, par, nd, t, a.runs)["median_ms"])
                    if a.baseline_bin and rep % 2 == 0:
                        base.append(parallax_sgm(a, pl, pr, par, nd, t, a.runs, a.baseline_bin)["median_ms"])
                c3.append(time_opencv(three, gl, gr, t, a.runs))
                if t == 1:  # MODE_SGBM does not use threads
                    cs.append(time_opencv(ref, gl, gr, 1, a.runs))
        row[f"cv3_ms_{t}"] = statistics.median(c3)
        if t == 1:
            row["sgbm_ms_1"] = statistics.median(cs)
        if px:
            row[f"px_ms_{t}"] = statistics.median(px)
            row[f"ratio_{t}"] = statistics.median(p / c for p, c in zip(px, c3))
            if t == 1:
                row["ratio_sgbm_1"] = statistics.median(p / c for p, c in zip(px, cs))
        if base:
            row[f"base_ms_{t}"] = statistics.median(base)
            row[f"base_ratio_{t}"] = statistics.median(b / c for b, c in zip(base, c3))
            row[f"vs_base_{t}"] = statistics.median(p / b for p, b in zip(px, base))
    cv2.setNumThreads(1)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", default=os.path.join(ROOT, "target", "release", "examples", "match_pair"))
    ap.add_argument("--cli", default=os.path.join(ROOT, "target", "release", "parallax"),
                    help="parallax binary (for --noise-study's render)")
    ap.add_argument("--baseline-bin", help="an older match_pair, timed in the same blocks (A/B: its ratio to 3WAY, and Parallax / baseline per pair)")
    ap.add_argument("--runs", type=int, default=7)
    ap.add_argument("--repeats", type=int, default=5,
                    help="alternating blocks of --runs calls per matcher; the median of the block medians is reported")
    ap.add_argument("--pin-cpu", type=int, default=1, help="core that all 1-thread runs are pinned to (-1: none)")
    ap.add_argument("--p1", type=int)
    ap.add_argument("--p2", type=int)
    ap.add_argument("--mode", choices=("paths8", "paths5"))
    ap.add_argument("--uniqueness", type=int)
    ap.add_argument("--disp12", type=int)
    ap.add_argument("--speckle-size", type=int)
    ap.add_argument("--speckle-range", type=float, help="pixels")
    ap.add_argument("--extra", default="", help='more match_pair options for Parallax, e.g. "--simd avx2 --p2 900" (a single token: --extra=--key)')
    ap.add_argument("--only", default="", help="pairs whose name contains this (comma: any of several)")
    ap.add_argument("--no-time", action="store_true")
    ap.add_argument("--opencv-only", action="store_true", help="skip Parallax (OpenCV figures only)")
    ap.add_argument("--noise-study", action="store_true")
    ap.add_argument("--noise-sigmas", default="6,12")
    ap.add_argument("--noise-seeds", default="1,2,3")
    ap.add_argument("--no-pairs", action="store_true", help="skip the ground-truth pairs (e.g. with --noise-study)")
    ap.add_argument("--json")
    a = ap.parse_args()
    if not a.opencv_only and not os.path.exists(a.bin):
        sys.exit(f"{a.bin} not found: cargo build --release -p parallax-matcher --examples")
    if a.noise_study and not os.path.exists(a.cli):
        sys.exit(f"{a.cli} not found: cargo build --release -p parallax-cli")
    only = a.only.split(",")
    items = [] if a.no_pairs else [p for p in pairs() if any(o in p[0] for o in only)]
    results, noise = [], None
    with tempfile.TemporaryDirectory() as tmp:
        for name, l, r, gt, scale, nd in items:
            nd = sgbm_pair.round16(nd)
            tag = name.replace("/", "_").replace(" ", "_")
            gl, gr, pl, pr = grey_copies(tmp, tag, l, r)
            ocv = os.path.join(tmp, tag + "_cv.pfm")
            opencv_sgbm(ocv, gl, gr, nd)
            row = dict(name=name, width=gl.shape[1], height=gl.shape[0], ndisp=nd, cv=evaluate(ocv, gt, scale))
            par = os.path.join(tmp, tag + "_px.pfm")
            if not a.opencv_only:
                parallax_sgm(a, pl, pr, par, nd, 1)
                row["px"] = evaluate(par, gt, scale)
            if name.startswith("kitti"):
                row["cv"].update(d1(ocv, gt, scale))
                if "px" in row:
                    row["px"].update(d1(par, gt, scale))
            if not a.no_time:
                time_pair(a, row, gl, gr, pl, pr, nd, tmp)
            results.append(row)
            p = row.get("px")
            print(f"{name}: " + (f"px {p['bad2_all']:.2f}/{p['bad2_est']:.2f} " if p else "")
                  + f"sgbm {row['cv']['bad2_all']:.2f}/{row['cv']['bad2_est']:.2f}", file=sys.stderr)
        if results:
            print_tables(a, results)
        if a.noise_study:
            noise = noise_study(a, tmp)
    if a.json:
        with open(a.json, "w") as f:
            json.dump(dict(args=vars(a), peer=sgbm_pair.PEER, results=results, noise=noise), f, indent=1)


def settings(a):
    over = sgm_overrides(a)
    peer = ", ".join(f"{k} {v}" for k, v in sgbm_pair.PEER.items())
    return (f"Parallax SGM: defaults{' + ' + shlex.join(over) if over else ''}. StereoSGBM: {peer} "
            f"(speckleRange in px; OpenCV multiplies it by 16). Disparities [0, N).")


def fmt(v, spec=".2f"):
    return "-" if v is None else format(v, spec)


def print_tables(a, results):
    print(f"\n{settings(a)}\n")
    has_px = "px" in results[0]
    n = len(results)
    mean = lambda side, k: sum(r[side][k] for r in results) / n  # noqa: E731
    print("| pair | size | ndisp | bad-2 all Parallax | bad-2 all SGBM | bad-2 est Parallax | bad-2 est SGBM | density P / SGBM (%) |")
    print("|---|---|---|---|---|---|---|---|")
    wins = 0
    for r in results:
        p, c = r.get("px"), r["cv"]
        ok = p is not None and p["bad2_all"] <= c["bad2_all"] and p["bad2_est"] <= c["bad2_est"]
        wins += ok
        mark = "" if ok or not p else " **(worse)**"
        g = lambda k: p[k] if p else None  # noqa: E731
        print(f"| {r['name']}{mark} | {r['width']}x{r['height']} | {r['ndisp']} | {fmt(g('bad2_all'))} | {c['bad2_all']:.2f} | "
              f"{fmt(g('bad2_est'))} | {c['bad2_est']:.2f} | {fmt(g('density'), '.1f')} / {c['density']:.1f} |")
    pm = (lambda k: mean("px", k)) if has_px else (lambda k: None)
    print(f"| **mean of {n}** | | | {fmt(pm('bad2_all'))} | {mean('cv', 'bad2_all'):.2f} | "
          f"{fmt(pm('bad2_est'))} | {mean('cv', 'bad2_est'):.2f} | {fmt(pm('density'), '.1f')} / {mean('cv', 'density'):.1f} |")
    if has_px:
        print(f"\nParallax SGM no worse than MODE_SGBM on both bad-2 all and bad-2 est: {wins} of {n} pairs.")
    kitti = [r for r in results if "d1_all" in r["cv"]]
    if kitti:
        print("\nKITTI D1 (bad: error > 3 px and > 5 % of GT; D1-all counts a missing estimate as bad, "
              "D1-est scores estimated pixels only; no interpolation):\n")
        print("| pair | D1-all Parallax | D1-all SGBM | D1-est Parallax | D1-est SGBM |")
        print("|---|---|---|---|---|")
        for r in kitti:
            p, c = r.get("px"), r["cv"]
            print(f"| {r['name']} | {fmt(p and p['d1_all'])} | {c['d1_all']:.2f} | {fmt(p and p['d1_est'])} | {c['d1_est']:.2f} |")
        km = lambda side, k: sum(r[side][k] for r in kitti) / len(kitti)  # noqa: E731
        print(f"| **mean of {len(kitti)}** | {fmt(km('px', 'd1_all') if has_px else None)} | {km('cv', 'd1_all'):.2f} | "
              f"{fmt(km('px', 'd1_est') if has_px else None)} | {km('cv', 'd1_est'):.2f} |")
    if "cv3_ms_1" not in results[0]:
        return
    gpd = lambda r, ms: r["width"] * r["height"] * r["ndisp"] / 1e9 / (ms * 1e-3)  # noqa: E731
    print(f"\nTimes (ms): median of {a.repeats} blocks of {a.runs} calls; ratio = Parallax / SGBM_3WAY, "
          f"median over adjacent blocks; 1-thread runs pinned to one core.\n")
    print("| pair | Parallax 1 thr | 3WAY 1 thr | ratio 1 thr | Parallax 2 thr | 3WAY 2 thr | ratio 2 thr | "
          "SGBM 1 thr | P / SGBM 1 thr | G pd/s P 1 thr | G pd/s 3WAY 1 thr | G pd/s SGBM 1 thr |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in results:
        g = r.get
        slow = has_px and (g("ratio_1") > 1.0 or g("ratio_2") > 1.0)
        print(f"| {r['name']}{' **(slower)**' if slow else ''} | {fmt(g('px_ms_1'))} | {r['cv3_ms_1']:.2f} | {fmt(g('ratio_1'))} | "
              f"{fmt(g('px_ms_2'))} | {r['cv3_ms_2']:.2f} | {fmt(g('ratio_2'))} | {r['sgbm_ms_1']:.2f} | {fmt(g('ratio_sgbm_1'))} | "
              f"{fmt(gpd(r, g('px_ms_1')) if has_px else None, '.3f')} | {gpd(r, r['cv3_ms_1']):.3f} | {gpd(r, r['sgbm_ms_1']):.3f} |")
    tot = lambda k: sum(r["width"] * r["height"] * r["ndisp"] for r in results) / 1e9 / (sum(r[k] for r in results) * 1e-3)  # noqa: E731
    print("")
    for t in (1, 2):
        print(f"MODE_SGBM_3WAY {t} thread(s): {tot(f'cv3_ms_{t}'):.3f} G pd/s over all pairs.")
    print(f"MODE_SGBM 1 thread: {tot('sgbm_ms_1'):.3f} G pd/s over all pairs.")
    if not has_px:
        return
    for t in (1, 2):
        ratios = [r[f"ratio_{t}"] for r in results]
        worst = max(results, key=lambda r: r[f"ratio_{t}"])
        print(f"{t} thread(s): Parallax no slower than 3WAY on {sum(q <= 1.0 for q in ratios)} of {n} pairs; "
              f"time ratio Parallax / 3WAY median {statistics.median(ratios):.2f} (min {min(ratios):.2f}, "
              f"worst {worst[f'ratio_{t}']:.2f} on {worst['name']}); Parallax {tot(f'px_ms_{t}'):.3f} G pd/s over all pairs.")
    ratios = [r["ratio_sgbm_1"] for r in results]
    print(f"1 thread vs MODE_SGBM: median ratio {statistics.median(ratios):.2f} (worst {max(ratios):.2f}).")
    if "vs_base_1" not in results[0]:
        return
    print(f"\nBaseline {a.baseline_bin} in the same blocks:\n")
    print("| pair | baseline / 3WAY 1 thr | Parallax / baseline 1 thr | baseline / 3WAY 2 thr | Parallax / baseline 2 thr |")
    print("|---|---|---|---|---|")
    for r in results:
        print(f"| {r['name']} | {r['base_ratio_1']:.2f} | {r['vs_base_1']:.3f} | {r['base_ratio_2']:.2f} | {r['vs_base_2']:.3f} |")
    for t in (1, 2):
        b = [r[f"base_ratio_{t}"] for r in results]
        v = [r[f"vs_base_{t}"] for r in results]
        print(f"{t} thread(s): baseline / 3WAY median {statistics.median(b):.2f} (min {min(b):.2f}, worst {max(b):.2f}); "
              f"Parallax / baseline median {statistics.median(v):.3f} (min {min(v):.3f}, max {max(v):.3f}); "
              f"baseline {tot(f'base_ms_{t}'):.3f} G pd/s.")


def noise_study(a, tmp):
    sigmas = [float(s) for s in a.noise_sigmas.split(",")]
    seeds = [int(s) for s in a.noise_seeds.split(",")]
    rows = []
    for sigma in sigmas:
        for seed in seeds:
            d = os.path.join(tmp, f"noise_{sigma:g}_{seed}")
            subprocess.run([a.cli, "render", "--seed", str(seed), "--noise-sigma", str(sigma), "--out", d],
                           check=True, capture_output=True, text=True)
            with open(os.path.join(d, "calib.txt")) as f:
                calib = dict(line.strip().split("=", 1) for line in f if "=" in line)
            nd = sgbm_pair.round16(int(calib["ndisp"]))
            gt = os.path.join(d, "disp0GT.pfm")
            gl, gr, pl, pr = grey_copies(tmp, f"noise_{sigma:g}_{seed}", os.path.join(d, "im0.png"), os.path.join(d, "im1.png"))
            ocv = os.path.join(d, "sgbm.pfm")
            opencv_sgbm(ocv, gl, gr, nd)
            row = dict(sigma=sigma, seed=seed, ndisp=nd, width=gl.shape[1], height=gl.shape[0], cv=evaluate(ocv, gt, None))
            if not a.opencv_only:
                par = os.path.join(d, "parallax.pfm")
                parallax_sgm(a, pl, pr, par, nd, 1)
                row["px"] = evaluate(par, gt, None)
            rows.append(row)
    print(f"\n### Noise study: rendered rock fields (`parallax render --noise-sigma S --seed K`), "
          f"{rows[0]['width']}x{rows[0]['height']}\n")
    print(f"{settings(a)}\n")
    print("| sigma (grey levels) | seed | ndisp | density P (%) | density SGBM (%) | bad-2 est P | bad-2 est SGBM | bad-2 all P | bad-2 all SGBM |")
    print("|---|---|---|---|---|---|---|---|---|")

    def line(label, seed, nd, rs):
        m = lambda side, k: None if side not in rs[0] else sum(r[side][k] for r in rs) / len(rs)  # noqa: E731
        print(f"| {label} | {seed} | {nd} | {fmt(m('px', 'density'), '.1f')} | {m('cv', 'density'):.1f} | "
              f"{fmt(m('px', 'bad2_est'))} | {m('cv', 'bad2_est'):.2f} | {fmt(m('px', 'bad2_all'))} | {m('cv', 'bad2_all'):.2f} |")

    for r in rows:
        line(f"{r['sigma']:g}", r["seed"], r["ndisp"], [r])
    for sigma in sigmas:
        line(f"**{sigma:g}: mean**", "", "", [r for r in rows if r["sigma"] == sigma])
    return rows


if __name__ == "__main__":
    main()
