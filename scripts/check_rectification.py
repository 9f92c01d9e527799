#!/usr/bin/env python3
"""Checks Parallax's rectification of the raw MYNT EYE S pairs against OpenCV.

For each pair: runs `parallax rectify --maps`, then OpenCV's stereoRectify
(CALIB_ZERO_DISPARITY, same alpha) + initUndistortRectifyMap + remap on the same
calibration, and reports
  * the max / 99th-percentile difference of the remap tables (px), over rectified
    pixels whose source lies inside the raw image,
  * the difference of P1/P2 (f, cx, cy),
  * the median |dy| of ratio-tested SIFT matches: raw, after Parallax, after OpenCV.
Exit status 1 when Parallax's median |dy| is not below --max-median-dy (0.7 px).

Comparison only: OpenCV is never a runtime dependency of Parallax.

usage: scripts/check_rectification.py [--parallax target/release/parallax]
       [--data ../shared/data/evision_mynteye_s_raw] [--calib crates/parallax-stereo/calib/mynteye_s.yml]
       [--alpha 0] [--json OUT.json]
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

import cv2
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RATIO = 0.75  # Lowe's ratio test
MAX_DX_FOR_MATCH = 200  # px; a stereo match is not farther apart than this


def read_pfm(path):
    with open(path, "rb") as f:
        assert f.readline().strip() == b"Pf"
        w, h = map(int, f.readline().split())
        scale = float(f.readline())
        data = np.frombuffer(f.read(), dtype="<f4" if scale < 0 else ">f4").reshape(h, w)
    return np.flipud(data).astype(np.float64)


def load_calib(path):
    fs = cv2.FileStorage(path, cv2.FILE_STORAGE_READ)
    get = lambda k: fs.getNode(k).mat()
    size_node = fs.getNode("imageSize")
    size = (int(size_node.at(0).real()), int(size_node.at(1).real()))
    return get("cameraMatrix1"), get("distCoeffs1"), get("cameraMatrix2"), get("distCoeffs2"), get("R"), get("T"), size


def median_dy(left, right):
    sift = cv2.SIFT_create()
    kl, dl = sift.detectAndCompute(left, None)
    kr, dr = sift.detectAndCompute(right, None)
    if dl is None or dr is None:
        return float("nan"), 0
    matches = cv2.BFMatcher().knnMatch(dl, dr, k=2)
    dys = []
    for m in matches:
        if len(m) == 2 and m[0].distance < RATIO * m[1].distance:
            pl, pr = kl[m[0].queryIdx].pt, kr[m[0].trainIdx].pt
            if abs(pl[0] - pr[0]) < MAX_DX_FOR_MATCH:
                dys.append(abs(pl[1] - pr[1]))
    return (float(np.median(dys)) if dys else float("nan")), len(dys)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--parallax", default=os.path.join(ROOT, "target", "release", "parallax"))
    ap.add_argument("--data", default=os.path.join(ROOT, "..", "shared", "data", "evision_mynteye_s_raw"))
    ap.add_argument("--calib", default=os.path.join(ROOT, "crates", "parallax-stereo", "calib", "mynteye_s.yml"))
    ap.add_argument("--alpha", type=float, default=0.0)
    ap.add_argument("--max-median-dy", type=float, default=0.7)
    ap.add_argument("--json")
    args = ap.parse_args()

    K1, D1, K2, D2, R, T, size = load_calib(args.calib)
    R1, R2, P1, P2, _Q, _, _ = cv2.stereoRectify(K1, D1, K2, D2, size, R, T, flags=cv2.CALIB_ZERO_DISPARITY, alpha=args.alpha)
    cv_maps = [cv2.initUndistortRectifyMap(K, D, Rr, P, size, cv2.CV_32FC1) for K, D, Rr, P in ((K1, D1, R1, P1), (K2, D2, R2, P2))]

    shot = os.path.join(args.data, "shot")
    pairs = [(f"Limg_{i}.png", f"Rimg_{i}.png") for i in range(8)] + [(f"L-raw-{i}.jpg", f"R-raw-{i}.jpg") for i in (1, 2)]
    rows, map_diffs = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for ln, rn in pairs:
            lp, rp = os.path.join(shot, ln), os.path.join(shot, rn)
            if not os.path.exists(lp):
                continue
            out = os.path.join(tmp, ln)
            subprocess.run([args.parallax, "rectify", "--left", lp, "--right", rp, "--calib", args.calib,
                            "--alpha", str(args.alpha), "--maps", "--out", out], check=True, capture_output=True)
            if not map_diffs:
                for side, (mx, my) in zip(("left", "right"), cv_maps):
                    px = read_pfm(os.path.join(out, f"{side}_map_x.pfm"))
                    py = read_pfm(os.path.join(out, f"{side}_map_y.pfm"))
                    inside = (mx >= 0) & (my >= 0) & (mx <= size[0] - 1) & (my <= size[1] - 1)
                    d = np.hypot(px - mx, py - my)[inside]
                    map_diffs.append({"side": side, "max_px": float(d.max()), "p99_px": float(np.percentile(d, 99)),
                                      "mean_px": float(d.mean())})
                with open(os.path.join(out, "calib.txt")) as f:
                    kv = dict(l.strip().split("=", 1) for l in f if "=" in l)
                cam0 = [float(v) for v in kv["cam0"].strip("[]").replace(";", " ").split()]
                p_diff = {"f_px": cam0[0] - P1[0, 0], "cx_px": cam0[2] - P1[0, 2], "cy_px": cam0[5] - P1[1, 2],
                          "baseline_mm": float(kv["baseline"]) + P2[0, 3] / P2[0, 0] * 1000.0}
            raw_l, raw_r = cv2.imread(lp, cv2.IMREAD_GRAYSCALE), cv2.imread(rp, cv2.IMREAD_GRAYSCALE)
            px_l = cv2.imread(os.path.join(out, "left.png"), cv2.IMREAD_GRAYSCALE)
            px_r = cv2.imread(os.path.join(out, "right.png"), cv2.IMREAD_GRAYSCALE)
            cv_l = cv2.remap(raw_l, *cv_maps[0], cv2.INTER_LINEAR)
            cv_r = cv2.remap(raw_r, *cv_maps[1], cv2.INTER_LINEAR)
            raw = median_dy(raw_l, raw_r)
            par = median_dy(px_l, px_r)
            ocv = median_dy(cv_l, cv_r)
            grey = float(np.abs(px_l.astype(int) - cv_l.astype(int))[cv_l > 0].mean())
            rows.append({"pair": ln, "raw_dy": raw[0], "parallax_dy": par[0], "parallax_matches": par[1],
                         "opencv_dy": ocv[0], "opencv_matches": ocv[1], "mean_abs_grey_diff_vs_opencv": grey})
    print(f"alpha {args.alpha}; OpenCV P1 f {P1[0,0]:.4f} cx {P1[0,2]:.4f} cy {P1[1,2]:.4f}; Parallax - OpenCV: "
          + ", ".join(f"{k} {v:+.2e}" for k, v in p_diff.items()))
    for m in map_diffs:
        print(f"map {m['side']:<5} |Parallax - OpenCV|: max {m['max_px']:.2e} px, p99 {m['p99_px']:.2e} px, mean {m['mean_px']:.2e} px")
    print(f"{'pair':<12} {'raw |dy|':>9} {'Parallax':>9} {'OpenCV':>9} {'matches':>8} {'grey diff':>9}")
    for r in rows:
        print(f"{r['pair']:<12} {r['raw_dy']:9.3f} {r['parallax_dy']:9.3f} {r['opencv_dy']:9.3f} {r['parallax_matches']:8d} {r['mean_abs_grey_diff_vs_opencv']:9.3f}")
    med = lambda k: float(np.median([r[k] for r in rows]))
    summary = {"alpha": args.alpha, "median_raw_dy": med("raw_dy"), "median_parallax_dy": med("parallax_dy"),
               "median_opencv_dy": med("opencv_dy"), "maps": map_diffs, "projection_diff": p_diff, "pairs": rows}
    print(f"median over pairs: raw {summary['median_raw_dy']:.3f} px, Parallax {summary['median_parallax_dy']:.3f} px, "
          f"OpenCV {summary['median_opencv_dy']:.3f} px")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(summary, f, indent=2)
    ok = summary["median_parallax_dy"] < args.max_median_dy
    print("PASS" if ok else "FAIL", f"(Parallax median |dy| < {args.max_median_dy} px)")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
