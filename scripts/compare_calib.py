#!/usr/bin/env python3
"""Compares `parallax calibrate` with OpenCV on the shared chessboard data sets.

    python3 scripts/compare_calib.py [--parallax target/release/parallax] [--data ../shared/data]

For each data set it runs `parallax calibrate --json` and OpenCV's findChessboardCorners +
cornerSubPix (winSize (11, 11), as OpenCV's stereo_calib.cpp) + calibrateCamera (each camera)
+ stereoCalibrate, both with CALIB_FIX_INTRINSIC (OpenCV's default, the issue's reference)
and with every intrinsic refined (CALIB_USE_INTRINSIC_GUESS), on OpenCV's corners and on
Parallax's corners (the same problem). It compares the corners (each Parallax corner against
the nearest OpenCV corner of the same image), RMS, fx and the baseline. For the Evision webcam
set it also rectifies the raw scene pair 0223091744L/R.jpg with both calibrations (Parallax's
through `parallax rectify --calib`, OpenCV's through stereoRectify + remap, both alpha -1),
matches SIFT features (Lowe ratio 0.75) and reports the median |dy| of the matches, as the
keypoints give it and after locating each match's 15x15 left patch in the right image to
sub-pixel by normalised cross-correlation (score >= 0.9; SIFT positions of coarse scales are
imprecise by tenths of a pixel, which hides the rectification's own error). The webcam's
boards cover a third of the image, so it does this also with k2 and k3 held at 0 in both
tools (Parallax's default there, as the coverage is under half; `--fix none` fits them;
OpenCV with CALIB_FIX_K2 | CALIB_FIX_K3).

Measurement only: Parallax never depends on Python or OpenCV.
"""

import argparse
import glob
import json
import os
import subprocess
import sys
import tempfile

import cv2
import numpy as np

PATTERN = (9, 6)
SQUARE_M = 0.025
WIN = (11, 11)
SUBPIX_CRITERIA = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 30, 0.01)
STEREO_CRITERIA = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 100, 1e-6)


def object_points():
    return np.array(
        [[c * SQUARE_M, r * SQUARE_M, 0] for r in range(PATTERN[1]) for c in range(PATTERN[0])],
        np.float32,
    )


def opencv_corners(path):
    g = cv2.imread(path, cv2.IMREAD_GRAYSCALE)
    ok, c = cv2.findChessboardCorners(
        g, PATTERN, cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE
    )
    if not ok:
        return None
    return cv2.cornerSubPix(g, c, WIN, (-1, -1), SUBPIX_CRITERIA)


def opencv_calibrate(left, right, size, refine_all, mono_flags=0):
    obj = [object_points()] * len(left)
    e1, k1, d1, _, _ = cv2.calibrateCamera(obj, left, size, None, None, flags=mono_flags)
    e2, k2, d2, _, _ = cv2.calibrateCamera(obj, right, size, None, None, flags=mono_flags)
    flags = (cv2.CALIB_USE_INTRINSIC_GUESS | mono_flags) if refine_all else cv2.CALIB_FIX_INTRINSIC
    rms, k1, d1, k2, d2, r, t, _, _ = cv2.stereoCalibrate(
        obj, left, right, k1, d1, k2, d2, size, flags=flags, criteria=STEREO_CRITERIA
    )
    return dict(rms=rms, mono=(e1, e2), k1=k1, d1=d1, k2=k2, d2=d2, r=r, t=t)


def run_parallax(binary, data_dir, out_dir, name, extra=()):
    rig = os.path.join(out_dir, f"{name}.yaml")
    report = os.path.join(out_dir, f"{name}.json")
    cmd = [
        binary, "calibrate",
        "--left", os.path.join(data_dir, "left*.jpg"),
        "--right", os.path.join(data_dir, "right*.jpg"),
        "--board", "9x6", "--square-m", str(SQUARE_M),
        "--out", rig, "--json", report,
    ]
    cmd += list(extra)
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    with open(report) as f:
        return rig, json.load(f)


def refined_dy(left, right, pl, pr, half=7, search=(6, 4), min_score=0.9):
    """|dy| of a match after locating the left patch in the right image to sub-pixel
    (normalised cross-correlation, parabola through the peak), or None."""
    (xl, yl), (xr, yr) = (int(round(pl[0])), int(round(pl[1]))), (int(round(pr[0])), int(round(pr[1])))
    h, w = left.shape
    sx, sy = search
    if not (half <= xl < w - half and half <= yl < h - half and half + sx <= xr < w - half - sx
            and half + sy <= yr < h - half - sy):
        return None
    patch = left[yl - half:yl + half + 1, xl - half:xl + half + 1]
    if patch.std() < 8:
        return None
    area = right[yr - half - sy:yr + half + sy + 1, xr - half - sx:xr + half + sx + 1]
    score = cv2.matchTemplate(area, patch, cv2.TM_CCOEFF_NORMED)
    _, best, _, (bx, by) = cv2.minMaxLoc(score)
    if best < min_score or not (0 < by < score.shape[0] - 1):
        return None
    a, b, c = score[by - 1, bx], score[by, bx], score[by + 1, bx]
    den = a - 2 * b + c
    sub = 0.5 * (a - c) / den if den != 0 else 0.0
    y_right = yr - sy + by + sub
    return abs(y_right - yl)


def median_dy(left, right, refine=False):
    sift = cv2.SIFT_create()
    k1, d1 = sift.detectAndCompute(left, None)
    k2, d2 = sift.detectAndCompute(right, None)
    if d1 is None or d2 is None:
        return float("nan"), 0
    matches = cv2.BFMatcher().knnMatch(d1, d2, k=2)
    good = [m for m, n in (p for p in matches if len(p) == 2) if m.distance < 0.75 * n.distance]
    if refine:
        dy = [refined_dy(left, right, k1[m.queryIdx].pt, k2[m.trainIdx].pt) for m in good]
        dy = [v for v in dy if v is not None]
    else:
        dy = [abs(k1[m.queryIdx].pt[1] - k2[m.trainIdx].pt[1]) for m in good]
    return (float(np.median(dy)) if dy else float("nan")), len(dy)


def compare(binary, data, name, out_dir):
    d = os.path.join(data, name)
    rig, rep = run_parallax(binary, d, out_dir, name)
    lefts = sorted(glob.glob(os.path.join(d, "left*.jpg")))
    cv_l, cv_r, px_l, px_r, diffs = [], [], [], [], []
    used = {v["left"]: v for v in rep["views"]}
    cv_found = 0
    for lp in lefts:
        rp = lp.replace(os.sep + "left", os.sep + "right")
        a, b = opencv_corners(lp), opencv_corners(rp)
        if a is not None and b is not None:
            cv_found += 1
            cv_l.append(a)
            cv_r.append(b)
        v = used.get(lp)
        if v is not None:
            px_l.append(np.array(v["corners_left"], np.float32).reshape(-1, 1, 2))
            px_r.append(np.array(v["corners_right"], np.float32).reshape(-1, 1, 2))
            for ours, theirs in ((v["corners_left"], a), (v["corners_right"], b)):
                if theirs is None:
                    continue
                o = np.array(ours)
                t = theirs.reshape(-1, 2)
                diffs += list(np.linalg.norm(o[:, None] - t[None], axis=2).min(axis=1))
    size = (rep["width"], rep["height"])
    rows = {}
    for corners, (L, R) in (("opencv", (cv_l, cv_r)), ("parallax", (px_l, px_r))):
        for refine in (False, True):
            rows[(corners, refine)] = opencv_calibrate(L, R, size, refine)
    diffs = np.array(diffs)
    result = dict(
        data=name,
        pairs=len(lefts),
        parallax_views=rep["views_used"],
        opencv_views=cv_found,
        corners_compared=int(diffs.size),
        corners_within_0p1=float((diffs <= 0.1).mean()) if diffs.size else float("nan"),
        corner_diff_median=float(np.median(diffs)) if diffs.size else float("nan"),
        corner_diff_max=float(diffs.max()) if diffs.size else float("nan"),
        parallax=dict(rms=rep["rms_px"], fx=rep["left"]["fx_px"], baseline_mm=rep["baseline_m"] * 1e3,
                      t_mm=[v * 1e3 for v in rep["translation_m"]]),
        opencv={
            f"{c} corners, {'refine all' if r else 'fix intrinsic'}": dict(
                rms=v["rms"], fx=float(v["k1"][0, 0]), baseline_mm=float(np.linalg.norm(v["t"]) * 1e3),
                t_mm=[float(x) * 1e3 for x in v["t"].ravel()])
            for (c, r), v in rows.items()
        },
    )
    if name == "evision_usb_webcam_stereo_calib":
        # the boards cover a third of the image: also with k2, k3 held at 0 in both tools
        rig_all, _ = run_parallax(binary, d, out_dir, name + "_all", ("--fix", "none"))
        cv_k23 = opencv_calibrate(cv_l, cv_r, size, False, cv2.CALIB_FIX_K2 | cv2.CALIB_FIX_K3)
        result["coverage"] = rep["coverage"]
        result["rectified_scene_dy"] = rectification_check(
            binary, d, size, out_dir,
            [("parallax calibrate (default: k2, k3 held at 0 for the low coverage)", rig),
             ("parallax calibrate --fix none (every term fitted)", rig_all)],
            [("OpenCV (default flags)", rows[("opencv", False)]), ("OpenCV (CALIB_FIX_K2 | CALIB_FIX_K3)", cv_k23)],
        )
    return result


def rectification_check(binary, d, size, out_dir, parallax_rigs, opencv_calibs):
    lp, rp = os.path.join(d, "0223091744L.jpg"), os.path.join(d, "0223091744R.jpg")
    gl, gr = cv2.imread(lp, cv2.IMREAD_GRAYSCALE), cv2.imread(rp, cv2.IMREAD_GRAYSCALE)
    pairs = [("raw (not rectified)", (gl, gr))]
    for k, (label, rig) in enumerate(parallax_rigs):
        rect_dir = os.path.join(out_dir, f"rectified{k}")
        subprocess.run([binary, "rectify", "--left", lp, "--right", rp, "--calib", rig, "--alpha", "-1",
                        "--out", rect_dir], check=True, stdout=subprocess.DEVNULL)
        pairs.append((label + " + parallax rectify", (
            cv2.imread(os.path.join(rect_dir, "left.png"), cv2.IMREAD_GRAYSCALE),
            cv2.imread(os.path.join(rect_dir, "right.png"), cv2.IMREAD_GRAYSCALE))))
    for label, cv in opencv_calibs:
        r1, r2, p1, p2, _, _, _ = cv2.stereoRectify(cv["k1"], cv["d1"], cv["k2"], cv["d2"], size, cv["r"],
                                                    cv["t"], flags=cv2.CALIB_ZERO_DISPARITY, alpha=-1)
        m1 = cv2.initUndistortRectifyMap(cv["k1"], cv["d1"], r1, p1, size, cv2.CV_32FC1)
        m2 = cv2.initUndistortRectifyMap(cv["k2"], cv["d2"], r2, p2, size, cv2.CV_32FC1)
        pairs.append((label + " + stereoRectify", (cv2.remap(gl, m1[0], m1[1], cv2.INTER_LINEAR),
                                                   cv2.remap(gr, m2[0], m2[1], cv2.INTER_LINEAR))))
    out = []
    for label, (a, b) in pairs:
        row = dict(rectified_by=label)
        for refine in (False, True):
            dy, n = median_dy(a, b, refine)
            row["patch_refined" if refine else "sift_keypoints"] = dict(median_dy=dy, matches=n)
        out.append(row)
    return out


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--parallax", default=os.path.join(here, "..", "target", "release", "parallax"))
    ap.add_argument("--data", default=os.environ.get("PARALLAX_DATA", os.path.join(here, "..", "..", "shared", "data")))
    ap.add_argument("--json", help="write the results here too")
    opts = ap.parse_args()
    out = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in ("opencv_stereo_calib_chessboard", "evision_usb_webcam_stereo_calib"):
            out.append(compare(opts.parallax, opts.data, name, tmp))
    for r in out:
        print(f"\n## {r['data']}: {r['parallax_views']}/{r['pairs']} pairs (OpenCV {r['opencv_views']})")
        print(f"corners: {r['corners_compared']} compared, {100 * r['corners_within_0p1']:.2f} % within 0.1 px of "
              f"cornerSubPix, median {r['corner_diff_median']:.4f} px, max {r['corner_diff_max']:.4f} px")
        print("| calibration | stereo RMS px | fx px | T mm | abs(T) mm |\n|---|---|---|---|---|")
        p = r["parallax"]
        print(f"| parallax calibrate | {p['rms']:.4f} | {p['fx']:.2f} | "
              f"({', '.join(f'{v:.2f}' for v in p['t_mm'])}) | {p['baseline_mm']:.3f} |")
        for k, v in r["opencv"].items():
            print(f"| OpenCV, {k} | {v['rms']:.4f} | {v['fx']:.2f} | "
                  f"({', '.join(f'{x:.2f}' for x in v['t_mm'])}) | {v['baseline_mm']:.3f} |")
        if "rectified_scene_dy" in r:
            s = r["rectified_scene_dy"]
            print(f"\ncoverage of the image's 8x6 cells by the corners: left {r['coverage']['left']:.2f}, "
                  f"right {r['coverage']['right']:.2f}")
            print("raw scene pair 0223091744L/R, SIFT matches (ratio 0.75), median |dy| px:")
            print("| rectified by | SIFT keypoints | matches refined by patch correlation |\n|---|---|---|")
            for row in s:
                a, b = row["sift_keypoints"], row["patch_refined"]
                print(f"| {row['rectified_by']} | {a['median_dy']:.3f} px ({a['matches']} matches) | "
                      f"{b['median_dy']:.3f} px ({b['matches']} matches) |")
    if opts.json:
        with open(opts.json, "w") as f:
            json.dump(out, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
