#!/usr/bin/env bash
# Golden outputs of a fixed set of commands, to check that a refactoring changes no result:
#   scripts/golden_outputs.sh OLD_BINARY old/ && scripts/golden_outputs.sh target/release/parallax new/
#   python3 scripts/golden_compare.py old/ new/
# Runs each command with binary $1 in folder $2 (stdout, stderr, exit status and files);
# golden_compare.py compares deterministic outputs byte for byte, timed ones by structure.
# Data: $PARALLAX_DATA or ../shared/data beside the repository.
set -u
REPO=$(cd "$(dirname "$0")/.." && pwd)
P=$(realpath "$1"); O=$2; D=$(realpath "${PARALLAX_DATA:-$REPO/../shared/data}")
rm -rf "$O"; mkdir -p "$O"; cd "$O"
run() { local name=$1; shift; "$P" "$@" >"$name.out" 2>"$name.err"; echo "rc=$?" >>"$name.out"; }
run design design --preset hyperion
run design_json design --preset hyperion --json
run design_set design --set camera.columns=80 --set camera.rows=60 --set compute.clock_mhz=200 --json
run sweep sweep --catalog $REPO/crates/parallax-design/catalog/cpus.toml --max-power-w 20 --json
run sweep_txt sweep --catalog $REPO/crates/parallax-design/catalog/cpus.toml --max-power-w 20 --plot plots
run calib_kitti calib show $D/kitti2012_000070/calib/000070.txt --json
run calib_mynt calib show $REPO/crates/parallax-stereo/calib/mynteye_s.yml --json
run calib_eth calib show $D/eth3d_two_view_training/two_view_training/delivery_area_1l/calib.txt
run rectify rectify --left $D/evision_mynteye_s_raw/shot/Limg_0.png --right $D/evision_mynteye_s_raw/shot/Rimg_0.png --calib $REPO/crates/parallax-stereo/calib/mynteye_s.yml --alpha 0 --out rect --maps
run disp_tsukuba disparity --left $D/middlebury2001/tsukuba/im3.png --right $D/middlebury2001/tsukuba/im4.png --num-disparities 32 --out tsukuba.pfm
run disp_eth disparity --left $D/eth3d_two_view_training/two_view_training/delivery_area_1l/im0.png --right $D/eth3d_two_view_training/two_view_training/delivery_area_1l/im1.png --calib $D/eth3d_two_view_training/two_view_training/delivery_area_1l/calib.txt --out eth.png
run disp_kitti disparity --left $D/kitti2012_000070/image_0/000070_10.png --right $D/kitti2012_000070/image_1/000070_10.png --calib $D/kitti2012_000070/calib/000070.txt --num-disparities 128 --decimate 2 --out kitti.pfm
run cloud_kitti cloud --left $D/kitti2012_000070/image_0/000070_10.png --right $D/kitti2012_000070/image_1/000070_10.png --calib $D/kitti2012_000070/calib/000070.txt --camera-height-m 1.65 --tilt-deg 0 --num-disparities 128 --out kitti.ply
run cloud_cam cloud --left $D/kitti2012_000070/image_0/000070_10.png --right $D/kitti2012_000070/image_1/000070_10.png --calib $D/kitti2012_000070/calib/000070.txt --ascii --decimate 2 --out kitti_cam.ply
run terrain_cloud terrain --cloud kitti.ply --cell-m 0.25 --extent-m 20x40 --out map_cloud --all-layers
run terrain_camcloud terrain --cloud kitti_cam.ply --camera-height-m 1.65 --tilt-deg 12 --out map_camcloud
run terrain_fit terrain --cloud kitti_cam.ply --fit-ground --out map_fit
run terrain_pair terrain --left $D/kitti2012_000070/image_0/000070_10.png --right $D/kitti2012_000070/image_1/000070_10.png --calib $D/kitti2012_000070/calib/000070.txt --camera-height-m 1.65 --tilt-deg 0 --num-disparities 128 --step-from means --overlay --out map_pair
run terrain_gt terrain --left $D/kitti2012_000070/colored_0/000070_10.png --disparity $D/kitti2012_000070/disp_noc/000070_10.png --calib $D/kitti2012_000070/calib/000070.txt --camera-height-m 1.65 --tilt-deg 0 --out map_gt
run render render --seed 7 --rocks 20 --out scenes/s7
run render2 render --seed 3 --rocks 10 --out scenes/s3
run fidelity fidelity --scenes scenes/s7 scenes/s3 --sizes 320x240,160x120 --json fidelity.json --out fid --fit
run fidelity_gt fidelity --scenes scenes/s7 --source gt --sizes /2 --json fidelity_gt.json
run fit fit $REPO/crates/parallax-bench/tests/fixtures/paper_table2_1ghz.json $REPO/crates/parallax-bench/tests/fixtures/paper_table2_700mhz.json --profile prof.toml --json
run fit_txt fit $REPO/crates/parallax-bench/tests/fixtures/paper_table2_1ghz.json $REPO/crates/parallax-bench/tests/fixtures/paper_table2_700mhz.json
run design_prof design --profile prof.toml --json
# timing-dependent (structure only)
run bench_stereo bench stereo --runs 2 --sizes 160x120,80x60 --json bench.json
run bench_pair bench stereo --left $D/middlebury2001/tsukuba/im3.png --right $D/middlebury2001/tsukuba/im4.png --runs 2 --num-disparities 32 --json bench_pair.json
run demo demo --runs 2 --out demo
run dist distributed --workers 2 --spawn --frames 2 --baseline-runs 2 --probe-runs 3 --json dist.json
run dist_paw distributed --workers 3 --spawn --pair-at-workers --frames 2 --baseline-runs 2 --probe-runs 3 --scene texture --json dist_paw.json
run net bench net --transport zenoh,tcp --sizes 1000,100000 --runs 5 --json net.json --plot net.png
# errors
run err_tilt cloud --left x.png --right y.png --calib c.txt --tilt-deg 5 --out x.ply
run err_tilt90 terrain --cloud kitti_cam.ply --camera-height-m 1.6 --tilt-deg 90 --out map90
run err_missing disparity --left nope.png --right nope2.png --out x.pfm
run err_pfm terrain --left $D/kitti2012_000070/image_0/000070_10.png --disparity foo.tiff --calib $D/kitti2012_000070/calib/000070.txt --camera-height-m 1.65 --tilt-deg 0 --out m
run err_sizes bench stereo --sizes 100x7 --runs 1
run err_net bench net --sizes 0 --runs 1
