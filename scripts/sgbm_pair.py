#!/usr/bin/env python3
"""OpenCV StereoSGBM on one pair, with the SGM issue's peer settings, written as PFM.

  sgbm_pair.py LEFT RIGHT OUT.pfm --num-disparities N [--mode sgbm|3way|hh|hh4] [--threads 1]

Peer settings (fixed): blockSize 5, P1 = 8*5*5 = 200, P2 = 32*5*5 = 800, preFilterCap 63,
uniquenessRatio 10, speckleWindowSize 100, speckleRange 32 (StereoSGBM multiplies it by 16
internally, so this is 32 px: unlike StereoBM, SGBM's speckleRange is in pixels),
disp12MaxDiff 1, minDisparity 0, numDisparities = N rounded up to a multiple of 16.

The grey image is OpenCV's imread(IMREAD_GRAYSCALE), exactly what `parallax disparity`
loads, so both matchers see the same pixels. StereoSGBM returns 1/16 px fixed point and marks
invalid pixels (no match, uniqueness, left-right check, speckles, the first numDisparities
columns) with (minDisparity - 1) * 16 = -16; every value below minDisparity * 16 becomes inf.
Used by crates/parallax-cli/tests/sgm_vs_sgbm.rs and scripts/compare_sgbm.py; needs numpy and
opencv-python-headless.
"""
import argparse

import cv2
import numpy as np

BLOCK = 5
PEER = dict(blockSize=BLOCK, P1=8 * BLOCK * BLOCK, P2=32 * BLOCK * BLOCK, preFilterCap=63,
            uniquenessRatio=10, speckleWindowSize=100, speckleRange=32, disp12MaxDiff=1, minDisparity=0)
MODES = {"sgbm": cv2.STEREO_SGBM_MODE_SGBM, "3way": cv2.STEREO_SGBM_MODE_SGBM_3WAY,
         "hh": cv2.STEREO_SGBM_MODE_HH, "hh4": cv2.STEREO_SGBM_MODE_HH4}
DISP_SCALE = 16  # StereoSGBM fixed point: 1/16 px


def round16(n):
    return (n + 15) // 16 * 16


def grey(path):
    img = cv2.imread(path, cv2.IMREAD_GRAYSCALE)
    if img is None:
        raise SystemExit(f"{path}: cannot read image")
    return img


def create(num_disparities, mode="sgbm"):
    """StereoSGBM with the peer settings; num_disparities is rounded up to a multiple of 16."""
    return cv2.StereoSGBM_create(numDisparities=round16(num_disparities), mode=MODES[mode], **PEER)


def to_pixels(raw):
    """StereoSGBM's int16 1/16-px map as float pixels, invalid (< minDisparity) as inf."""
    d = raw.astype(np.float32) / DISP_SCALE
    d[raw < PEER["minDisparity"] * DISP_SCALE] = np.inf
    return d


def write_pfm(path, d):
    with open(path, "wb") as f:
        f.write(b"Pf\n%d %d\n-1\n" % (d.shape[1], d.shape[0]))
        f.write(np.ascontiguousarray(d[::-1]).astype("<f4").tobytes())


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("left")
    ap.add_argument("right")
    ap.add_argument("out")
    ap.add_argument("--num-disparities", type=int, required=True)
    ap.add_argument("--mode", default="sgbm", choices=sorted(MODES))
    ap.add_argument("--threads", type=int, default=1,
                    help="cv2.setNumThreads (3way and hh4 split the image into one stripe per thread)")
    a = ap.parse_args()
    cv2.setNumThreads(a.threads)
    raw = create(a.num_disparities, a.mode).compute(grey(a.left), grey(a.right))
    write_pfm(a.out, to_pixels(raw))


if __name__ == "__main__":
    main()
