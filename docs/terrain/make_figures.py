#!/usr/bin/env python3
"""Regenerates the README figures of docs/terrain: for each real pair, `parallax terrain`
on the dataset's ground-truth disparity (the reference, independent of the matcher) and,
for KITTI 2012 000070, on Parallax's own matcher too (`*_sgm.png`), then the class overlay
on the left image beside the top-down map, one small PNG per scene.

Run from the repository root after `cargo build --release -p parallax-cli`:
    python3 docs/terrain/make_figures.py [--data ../shared/data]
"""
import argparse
import pathlib
import subprocess
import tempfile

from PIL import Image

HEIGHT_PX = 440  # height of each composite (the pictures' legend strips stay readable)
GAP_PX = 6

# KITTI 2015 ships no calibration here; these frames are 1242 px wide like the 2011_09_26
# raw drives, so use that day's rectified P_rect_02 / P_rect_03 (f, c, baseline 0.5327 m).
# Unverified for these frames (see shared/data/DATASETS.md).
KITTI2015_CALIB = """cam0=[721.5377 0 609.5593; 0 721.5377 172.854; 0 0 1]
cam1=[721.5377 0 609.5593; 0 721.5377 172.854; 0 0 1]
doffs=0
baseline=532.7
width=1242
height=375
ndisp=128
"""

KITTI_MAP = ["--camera-height-m", "1.65", "--tilt-deg", "0", "--extent-m", "16x24", "--cell-m", "0.25", "--px-per-cell", "4"]


def scenes(data: pathlib.Path, tmp: pathlib.Path):
    k12 = data / "kitti2012_000070"
    yield "kitti2012_000070", [
        "--left", k12 / "colored_0/000070_10.png", "--calib", k12 / "calib/000070.txt",
        "--disparity", k12 / "disp_occ/000070_10.png", *KITTI_MAP]
    # the same frame through Parallax's own matcher (SGM, the command's default), to show
    # beside the ground-truth map
    yield "kitti2012_000070_sgm", [
        "--left", k12 / "colored_0/000070_10.png", "--right", k12 / "colored_1/000070_10.png",
        "--calib", k12 / "calib/000070.txt", *KITTI_MAP]
    calib15 = tmp / "kitti2015_calib.txt"
    calib15.write_text(KITTI2015_CALIB)
    k15 = data / "kitti2015_3frames"
    for frame in ["000045", "000062"]:
        yield f"kitti2015_{frame}", [
            "--left", k15 / f"leftimage/{frame}_10.png", "--calib", calib15,
            "--disparity", k15 / f"dispnoc0/{frame}_10.png", *KITTI_MAP]
    eth = data / "eth3d_two_view_training"
    for scene, extra in [("playground_1l", ["--max-height-m", "2.0"]), ("forest_1s", []), ("forest_2s", [])]:
        yield f"eth3d_{scene}", [
            "--left", eth / f"two_view_training/{scene}/im0.png",
            "--calib", eth / f"two_view_training/{scene}/calib.txt",
            "--disparity", eth / f"two_view_training_gt/{scene}/disp0GT.pfm",
            "--fit-ground", "--extent-m", "8x10", "--px-per-cell", "4", *extra]


def composite(out_dir: pathlib.Path, target: pathlib.Path):
    overlay = Image.open(out_dir / "overlay.png").convert("RGB")
    top = Image.open(out_dir / "map.png").convert("RGB")
    overlay = overlay.resize((round(overlay.width * HEIGHT_PX / overlay.height), HEIGHT_PX), Image.LANCZOS)
    top = top.resize((round(top.width * HEIGHT_PX / top.height), HEIGHT_PX), Image.LANCZOS)
    canvas = Image.new("RGB", (overlay.width + GAP_PX + top.width, HEIGHT_PX), (255, 255, 255))
    canvas.paste(overlay, (0, 0))
    canvas.paste(top, (overlay.width + GAP_PX, 0))
    canvas.quantize(colors=192, method=Image.MEDIANCUT).save(target, optimize=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", default="../shared/data")
    ap.add_argument("--bin", default="target/release/parallax")
    args = ap.parse_args()
    data = pathlib.Path(args.data)
    here = pathlib.Path(__file__).resolve().parent
    with tempfile.TemporaryDirectory() as t:
        tmp = pathlib.Path(t)
        for name, flags in scenes(data, tmp):
            out = tmp / name
            cmd = [args.bin, "terrain", *map(str, flags), "--overlay", "--out", str(out)]
            res = subprocess.run(cmd, check=True, capture_output=True, text=True)
            print(f"== {name}\n{res.stdout}")
            composite(out, here / f"{name}.png")


if __name__ == "__main__":
    main()
