#!/usr/bin/env python3
"""Parameter search for Parallax SGM against OpenCV StereoSGBM (the issue's peer settings).

Scores each configuration (a string of match_pair options, one per argument) on the 53
ground-truth pairs of shared/data and on the rendered rock fields at sensor noise sigma 6 and
12 (seeds 1-3), exactly as compare_sgbm.py does (same grey images, same disparity ranges,
shared/tools/eval_disparity.py's scoring, KITTI D1 as compare_sgbm.d1), but keeps the grey
copies, the renders and the StereoSGBM scores in a cache folder so that each configuration
costs only the Parallax runs (delete the cache folder after changing the data, the renderer or
OpenCV). Prints one summary line per configuration (pairs no worse on both bad-2 figures, mean
bad-2 all / est, KITTI D1-all, sigma 6 and 12 density / bad-2 est, whether every accuracy and
density item holds, the pairs that fail) and appends it with the per-pair figures as JSON to
--out. Options are match_pair's (see crates/parallax-matcher/examples/match_pair.rs), over the
SGM defaults.

  scripts/sgm_search.py [--cache DIR] [--out results.jsonl] [--bin match_pair] "CONFIG" ...
  e.g. scripts/sgm_search.py "" "--uniqueness_ratio 5" "--uniqueness_ratio 5 --p2 120"
"""
import argparse
import json
import os
import shlex
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from compare_opencv import EVAL, ROOT, pairs  # noqa: E402
import compare_sgbm  # noqa: E402
import sgbm_pair  # noqa: E402

sys.path.insert(0, os.path.dirname(EVAL))
import eval_disparity  # noqa: E402


def score(est_path, gt, scale):
    est = eval_disparity.load(est_path, None)
    g = eval_disparity.load(gt, scale)
    return eval_disparity.score(est, g)


def prepare(cache, cli):
    """Grey copies, renders and StereoSGBM scores, once per cache folder."""
    index = os.path.join(cache, "index.json")
    if os.path.exists(index):
        with open(index) as f:
            return json.load(f)
    os.makedirs(cache, exist_ok=True)
    items = []
    for name, l, r, gt, scale, nd in pairs():
        nd = sgbm_pair.round16(nd)
        tag = name.replace("/", "_").replace(" ", "_")
        gl, gr, pl, pr = compare_sgbm.grey_copies(cache, tag, l, r)
        ocv = os.path.join(cache, tag + "_cv.pfm")
        compare_sgbm.opencv_sgbm(ocv, gl, gr, nd)
        cv = score(ocv, gt, scale)
        if name.startswith("kitti"):
            cv.update(compare_sgbm.d1(ocv, gt, scale))
        items.append(dict(kind="pair", name=name, left=pl, right=pr, gt=gt, scale=scale, nd=nd, cv=cv))
    for sigma in (6.0, 12.0):
        for seed in (1, 2, 3):
            tag = f"noise_{sigma:g}_{seed}"
            d = os.path.join(cache, tag)
            subprocess.run([cli, "render", "--seed", str(seed), "--noise-sigma", str(sigma), "--out", d],
                           check=True, capture_output=True, text=True)
            with open(os.path.join(d, "calib.txt")) as f:
                calib = dict(line.strip().split("=", 1) for line in f if "=" in line)
            nd = sgbm_pair.round16(int(calib["ndisp"]))
            gt = os.path.join(d, "disp0GT.pfm")
            gl, gr, pl, pr = compare_sgbm.grey_copies(cache, tag, os.path.join(d, "im0.png"), os.path.join(d, "im1.png"))
            ocv = os.path.join(d, "sgbm.pfm")
            compare_sgbm.opencv_sgbm(ocv, gl, gr, nd)
            items.append(dict(kind="noise", name=tag, sigma=sigma, left=pl, right=pr, gt=gt, scale=None, nd=nd,
                              cv=score(ocv, gt, None)))
    with open(index, "w") as f:
        json.dump(items, f)
    return items


def run_config(a, items, config):
    opts = shlex.split(config)
    out = os.path.join(a.cache, f"px_{os.getpid()}.pfm")
    rows = []
    for it in items:
        cmd = [a.bin, it["left"], it["right"], out, "--algorithm", "sgm", "--disparity_range", str(it["nd"]),
               "--min_disparity", "0", "--threads", "1"] + opts
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            sys.exit(f"match_pair failed: {shlex.join(cmd)}\n{r.stderr.strip()}")
        px = score(out, it["gt"], it["scale"])
        if it["name"].startswith("kitti"):
            px.update(compare_sgbm.d1(out, it["gt"], it["scale"]))
        rows.append(dict(it, px=px))
    ps = [r for r in rows if r["kind"] == "pair"]
    n = len(ps)
    m = lambda side, k, rs: sum(r[side][k] for r in rs) / len(rs)  # noqa: E731
    wins = [r for r in ps if r["px"]["bad2_all"] <= r["cv"]["bad2_all"] and r["px"]["bad2_est"] <= r["cv"]["bad2_est"]]
    kit = [r for r in ps if "d1_all" in r["cv"]]
    res = dict(config=config, wins=len(wins), n=n,
               losers=[r["name"] for r in ps if r not in wins],
               all=m("px", "bad2_all", ps), est=m("px", "bad2_est", ps), dens=m("px", "density", ps),
               cv_all=m("cv", "bad2_all", ps), cv_est=m("cv", "bad2_est", ps),
               d1=m("px", "d1_all", kit), cv_d1=m("cv", "d1_all", kit),
               per_pair={r["name"]: [r["px"]["bad2_all"], r["px"]["bad2_est"], r["px"]["density"]] for r in ps})
    for s in (6.0, 12.0):
        ns = [r for r in rows if r["kind"] == "noise" and r["sigma"] == s]
        res[f"s{s:g}"] = [m("px", "density", ns), m("px", "bad2_est", ns), m("cv", "density", ns), m("cv", "bad2_est", ns)]
    return res


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", default=os.path.join(ROOT, "target", "release", "examples", "match_pair"))
    ap.add_argument("--cli", default=os.path.join(ROOT, "target", "release", "parallax"))
    ap.add_argument("--cache", default="/tmp/sgm_search_cache")
    ap.add_argument("--out", default="sgm_search.jsonl")
    ap.add_argument("configs", nargs="+")
    a = ap.parse_args()
    items = prepare(a.cache, a.cli)
    for c in a.configs:
        r = run_config(a, items, c)
        s6, s12 = r["s6"], r["s12"]
        ok = (r["all"] <= r["cv_all"] and r["est"] <= r["cv_est"] and r["d1"] <= r["cv_d1"]
              and s6[0] >= s6[2] and s6[1] <= s6[3] and s12[0] >= s12[2] and s12[1] <= s12[3])
        print(f"{r['wins']:2d}/{r['n']} all {r['all']:.2f} est {r['est']:.2f} D1 {r['d1']:.2f} "
              f"s6 {s6[0]:.1f}/{s6[1]:.2f} s12 {s12[0]:.1f}/{s12[1]:.2f} {'OK ' if ok else 'no '}| {c} "
              f"| worse: {', '.join(x.split('/')[-1] for x in r['losers'])}", flush=True)
        with open(a.out, "a") as f:
            f.write(json.dumps(r) + "\n")


if __name__ == "__main__":
    main()
