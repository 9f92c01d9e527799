#!/usr/bin/env python3
"""OpenCV StereoBM on one pair, with Parallax's default matcher settings, written as PFM.

  stereobm_pair.py LEFT RIGHT OUT.pfm --num-disparities N [--window 9]

The grey image is OpenCV's imread(IMREAD_GRAYSCALE), exactly what `parallax disparity`
loads (libpng's conversion for colour PNGs), so both matchers see the same pixels. Invalid pixels become inf. Used by the CI test
crates/parallax-cli/tests/opencv_compat.rs; needs numpy and opencv-python-headless.
"""
import argparse

import cv2
import numpy as np


def grey(path):
    img = cv2.imread(path, cv2.IMREAD_GRAYSCALE)
    if img is None:
        raise SystemExit(f"{path}: cannot read image")
    return img


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("left")
    ap.add_argument("right")
    ap.add_argument("out")
    ap.add_argument("--num-disparities", type=int, required=True)
    ap.add_argument("--window", type=int, default=9)
    a = ap.parse_args()
    nd = (a.num_disparities + 15) // 16 * 16
    bm = cv2.StereoBM_create(numDisparities=nd, blockSize=a.window)
    # Parallax's defaults (parallax_matcher::MatcherParams::default()).
    bm.setPreFilterType(cv2.STEREO_BM_PREFILTER_XSOBEL)
    bm.setPreFilterSize(9)
    bm.setPreFilterCap(31)
    bm.setTextureThreshold(10)
    bm.setUniquenessRatio(15)
    bm.setSpeckleWindowSize(100)
    bm.setSpeckleRange(32)  # 2 px in StereoBM's 1/16 px units
    bm.setDisp12MaxDiff(1)
    bm.setMinDisparity(0)
    d = bm.compute(grey(a.left), grey(a.right)).astype(np.float32) / 16.0
    d[d < 0] = np.inf
    with open(a.out, "wb") as f:
        f.write(b"Pf\n%d %d\n-1\n" % (d.shape[1], d.shape[0]))
        f.write(np.ascontiguousarray(d[::-1]).astype("<f4").tobytes())


if __name__ == "__main__":
    main()
