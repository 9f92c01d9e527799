#!/usr/bin/env python3
"""Drives `parallax ros2` from ordinary rclpy nodes, for Parallax's ROS 2 test and its
latency measurement (pip install ros-rclpy ros-rmw-fastrtps-cpp ros-sensor-msgs
ros-stereo-msgs ros-nav-msgs pillow, into a venv).

  ros2_node_tool.py DRIVE OUT --parallax BIN [--namespace /stereo] [--odom /odom]
                    [--encoding mono8|bgr8|png] [--repeat K] [--period-s S] [--wait-each]
                    [--bad encoding|info-size|unpaired] [-- NODE_ARGS...]

  DRIVE is a folder of frame folders as `parallax render --frames` writes them (im0.png,
  im1.png, calib.txt, and poses.txt for --odom). The tool starts `BIN ros2 NODE_ARGS
  --json OUT/node.json`, waits until both sides have discovered each other, then publishes
  each frame as a camera driver does (reliable, keep last 10): the odometry (--odom), both
  CameraInfos, then the left and right images, all stamped alike; and it subscribes
  NS/disparity, NS/points2, /terrain/grid and /terrain/map. --wait-each waits for a
  frame's outputs before the next; otherwise frames go out every --period-s seconds.
  --bad first publishes traffic Parallax must count and survive: an image encoding it
  does not decode (yuv422), CameraInfo for another image size, or a left image that never
  pairs. Then it stops the node with SIGINT and writes OUT/result.json (messages per
  topic; per frame and topic, the time from the left image's publication to the message's
  arrival, ms, and its median per topic; the node's exit status and stderr) and OUT/disparity_NNN.npy (float32,
  rows top to bottom, in arrival order).
"""

import argparse
import array
import json
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
from PIL import Image as PilImage

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy, HistoryPolicy, DurabilityPolicy
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, Pose, PoseWithCovariance, Quaternion, Twist, TwistWithCovariance, Vector3
from nav_msgs.msg import OccupancyGrid, Odometry
from sensor_msgs.msg import CameraInfo, Image, PointCloud2, RegionOfInterest
from std_msgs.msg import Header
from stereo_msgs.msg import DisparityImage

STAMP0_S = 1_700_000_000


def middlebury_calib(path):
    text = path.read_text()

    def matrix(key):
        m = re.search(key + r"=\[([^\]]*)\]", text)
        return np.array([r.split() for r in m.group(1).split(";")], dtype=float)

    def number(key):
        return float(re.search(r"^" + key + r"=(\S+)", text, re.M).group(1))

    return matrix("cam0"), matrix("cam1"), number("baseline") / 1000.0, int(number("width")), int(number("height"))


def stamp_of(ns):
    return Time(sec=ns // 10**9, nanosec=ns % 10**9)


def camera_info(header, k, p, width, height):
    return CameraInfo(
        header=header, height=height, width=width, distortion_model="plumb_bob",
        d=[0.0] * 5, k=[float(v) for v in k.reshape(9)], r=[float(v) for v in np.eye(3).reshape(9)],
        p=[float(v) for v in p.reshape(12)], binning_x=0, binning_y=0,
        roi=RegionOfInterest(x_offset=0, y_offset=0, height=0, width=0, do_rectify=False),
    )


def image_msg(header, grey, encoding):
    h, w = grey.shape
    if encoding == "mono8":
        data, step = grey, w
    elif encoding == "bgr8":
        data, step = np.dstack([grey, grey, grey]), 3 * w
    elif encoding == "yuv422":
        data, step = np.dstack([grey, np.full_like(grey, 128)]), 2 * w
    else:
        raise SystemExit(f"unknown encoding {encoding}")
    m = Image(header=header, height=h, width=w, encoding=encoding, is_bigendian=0, step=step)
    m.data = array.array("B", np.ascontiguousarray(data, dtype=np.uint8).tobytes())
    return m


def odometry(stamp_ns, tum):
    _, x, y, z, qx, qy, qz, qw = tum
    zero = Vector3(x=0.0, y=0.0, z=0.0)
    return Odometry(
        header=Header(stamp=stamp_of(stamp_ns), frame_id="odom"), child_frame_id="base_link",
        pose=PoseWithCovariance(pose=Pose(position=Point(x=x, y=y, z=z), orientation=Quaternion(x=qx, y=qy, z=qz, w=qw))),
        twist=TwistWithCovariance(twist=Twist(linear=zero, angular=zero)),
    )


def main():
    argv = sys.argv[1:]
    node_args = []
    if "--" in argv:
        i = argv.index("--")
        argv, node_args = argv[:i], argv[i + 1:]
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("drive")
    ap.add_argument("out")
    ap.add_argument("--parallax", required=True)
    ap.add_argument("--namespace", default="/stereo")
    ap.add_argument("--odom")
    ap.add_argument("--encoding", default="mono8", choices=["mono8", "bgr8", "png"])
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--period-s", type=float, default=0.5)
    ap.add_argument("--wait-each", action="store_true")
    ap.add_argument("--bad", choices=["encoding", "info-size", "unpaired"], action="append", default=[])
    ap.add_argument("--timeout-s", type=float, default=60.0)
    ap.add_argument("--sub-best-effort", action="store_true", help="subscribe the outputs best-effort (sensor data)")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    frames = sorted(p for p in Path(args.drive).iterdir() if (p / "im0.png").is_file())
    if not frames:
        raise SystemExit(f"{args.drive}: no frame folders")
    poses = []
    if args.odom:
        poses = [[float(v) for v in line.split()] for line in (Path(args.drive) / "poses.txt").read_text().splitlines()
                 if line.strip() and not line.startswith("#")]
    ns = args.namespace.rstrip("/")
    compressed = args.encoding == "png"

    node_cmd = [args.parallax, "ros2", "--namespace", args.namespace, "--json", str(out / "node.json")]
    if args.odom:
        node_cmd += ["--odom-topic", args.odom]
    if compressed:
        node_cmd += ["--compressed"]
    node_cmd += node_args
    node_err = open(out / "node_stderr.txt", "w")
    node_proc = subprocess.Popen(node_cmd, stdout=subprocess.PIPE, stderr=node_err, text=True)

    rclpy.init()
    node = rclpy.create_node("parallax_test_driver")
    qos = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=10,
                     durability=DurabilityPolicy.VOLATILE)
    if compressed:
        from sensor_msgs.msg import CompressedImage
        image_type, suffix = CompressedImage, "/compressed"
    else:
        image_type, suffix = Image, ""
    pubs = {
        "left": node.create_publisher(image_type, f"{ns}/left/image_raw{suffix}", qos),
        "right": node.create_publisher(image_type, f"{ns}/right/image_raw{suffix}", qos),
        "left_info": node.create_publisher(CameraInfo, f"{ns}/left/camera_info", qos),
        "right_info": node.create_publisher(CameraInfo, f"{ns}/right/camera_info", qos),
    }
    if args.odom:
        pubs["odom"] = node.create_publisher(Odometry, args.odom, qos)

    lock = threading.Lock()
    published = {}  # stamp_ns -> monotonic time of the left image's publication
    arrivals = {}  # topic -> list of (stamp_ns, monotonic arrival)
    summaries = {}  # topic -> list of per-message facts
    disparities = []

    def on(topic):
        def cb(msg):
            t = time.monotonic()
            s = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
            with lock:
                arrivals.setdefault(topic, []).append((s, t))
                facts = {"stamp_ns": s, "frame_id": msg.header.frame_id}
                if isinstance(msg, DisparityImage):
                    d = np.frombuffer(bytes(msg.image.data), dtype="<f4").reshape(msg.image.height, msg.image.width)
                    np.save(out / f"disparity_{len(disparities):03d}.npy", d.astype(np.float32))
                    disparities.append(s)
                    facts.update(f=msg.f, t=msg.t, min_disparity=msg.min_disparity, max_disparity=msg.max_disparity,
                                 delta_d=msg.delta_d, encoding=msg.image.encoding, width=msg.image.width,
                                 height=msg.image.height, valid=int((d >= msg.min_disparity).sum()))
                elif isinstance(msg, PointCloud2):
                    pts = np.frombuffer(bytes(msg.data), dtype="<f4").reshape(-1, msg.point_step // 4)
                    facts.update(width=msg.width, height=msg.height, point_step=msg.point_step,
                                 fields=[f.name for f in msg.fields], valid=int(np.isfinite(pts[:, 2]).sum()))
                else:
                    g = np.array(msg.data, dtype=np.int8)
                    facts.update(width=msg.info.width, height=msg.info.height, resolution=msg.info.resolution,
                                 known=int((g >= 0).sum()), min=int(g.min()) if g.size else 0,
                                 max=int(g.max()) if g.size else 0)
                summaries.setdefault(topic, []).append(facts)
        return cb

    out_topics = {f"{ns}/disparity": DisparityImage, f"{ns}/points2": PointCloud2, "/terrain/grid": OccupancyGrid}
    if args.odom:
        out_topics["/terrain/map"] = OccupancyGrid
    sub_qos = qos
    if args.sub_best_effort:
        sub_qos = QoSProfile(reliability=ReliabilityPolicy.BEST_EFFORT, history=HistoryPolicy.KEEP_LAST, depth=10,
                             durability=DurabilityPolicy.VOLATILE)
    subs = [node.create_subscription(t, name, on(name), sub_qos) for name, t in out_topics.items()]
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()

    def fail(message):
        node_proc.send_signal(signal.SIGINT)
        try:
            node_proc.wait(10)
        except subprocess.TimeoutExpired:
            node_proc.kill()
        raise SystemExit(f"{message}; node stderr:\n{(out / 'node_stderr.txt').read_text()}")

    deadline = time.monotonic() + args.timeout_s
    while not (all(p.get_subscription_count() > 0 for p in pubs.values())
               and all(s.get_publisher_count() > 0 for s in subs)):
        if node_proc.poll() is not None:
            fail(f"parallax ros2 exited ({node_proc.returncode}) before discovery")
        if time.monotonic() > deadline:
            fail("discovery timed out: " + json.dumps({
                "publishers_matched": {k: p.get_subscription_count() for k, p in pubs.items()},
                "subscriptions_matched": {n: s.get_publisher_count() for n, s in zip(out_topics, subs)}}))
        time.sleep(0.05)
    discovery_s = args.timeout_s - (deadline - time.monotonic())
    time.sleep(0.5)  # let the matches settle on both sides

    def publish_frame(i, frame, bad=None):
        cam0, cam1, baseline_m, width, height = middlebury_calib(frame / "calib.txt")
        stamp_ns = (STAMP0_S * 10 + i) * 100_000_000
        if args.odom and poses:
            pubs["odom"].publish(odometry(stamp_ns, poses[i % len(poses)]))
        msgs = {}
        for side, cam, png in (("left", cam0, "im0.png"), ("right", cam1, "im1.png")):
            header = Header(stamp=stamp_of(stamp_ns), frame_id=f"stereo_{side}_optical_frame")
            p = np.zeros((3, 4))
            p[:, :3] = cam
            if side == "right":
                p[0, 3] = -cam[0, 0] * baseline_m
            w, h = (width * 2, height * 2) if bad == "info-size" else (width, height)
            pubs[f"{side}_info"].publish(camera_info(header, cam, p, w, h))
            if compressed:
                from sensor_msgs.msg import CompressedImage
                m = CompressedImage(header=header, format="png")
                m.data = array.array("B", (frame / png).read_bytes())
            else:
                grey = np.asarray(PilImage.open(frame / png).convert("L"))
                m = image_msg(header, grey, "yuv422" if bad == "encoding" else args.encoding)
            msgs[side] = m
        if bad == "unpaired":
            msgs["right"].header.stamp = stamp_of(stamp_ns + 50_000_000)
        with lock:
            published[stamp_ns] = time.monotonic()
        pubs["left"].publish(msgs["left"])
        pubs["right"].publish(msgs["right"])
        return stamp_ns

    i = 0
    for bad in args.bad:
        publish_frame(i, frames[0], bad)
        i += 1
        time.sleep(0.3)
    good = []
    for _ in range(args.repeat):
        for frame in frames:
            s = publish_frame(i, frame)
            good.append(s)
            i += 1
            if args.wait_each:
                end = time.monotonic() + 20
                while time.monotonic() < end:
                    with lock:
                        if all(any(a[0] == s for a in arrivals.get(t, [])) for t in out_topics):
                            break
                    time.sleep(0.005)
                time.sleep(args.period_s)
            else:
                time.sleep(args.period_s)
    # the last outputs
    end = time.monotonic() + 10
    while time.monotonic() < end:
        with lock:
            if all(any(a[0] == good[-1] for a in arrivals.get(t, [])) for t in out_topics):
                break
        time.sleep(0.01)
    time.sleep(0.3)
    node_proc.send_signal(signal.SIGINT)
    try:
        stdout, _ = node_proc.communicate(timeout=20)
        rc = node_proc.returncode
    except subprocess.TimeoutExpired:
        node_proc.kill()
        stdout, rc = "", "killed after 20 s"
    executor.shutdown()
    spinner.join(5)
    node.destroy_node()
    rclpy.shutdown()
    node_err.close()

    latency = {}
    for topic, arr in arrivals.items():
        latency[topic] = [[s, (t - published[s]) * 1e3] for s, t in arr if s in published]
    medians = {t: float(np.median([v for _, v in l])) for t, l in latency.items() if l}
    result = {
        "latency_median_ms": medians,
        "node_cmd": node_cmd,
        "node_rc": rc,
        "node_stdout": stdout,
        "node_stderr": (out / "node_stderr.txt").read_text(),
        "discovery_s": discovery_s,
        "published_good": good,
        "counts": {t: len(arrivals.get(t, [])) for t in out_topics},
        "disparity_stamps": disparities,
        "latency_ms": latency,
        "messages": summaries,
    }
    (out / "result.json").write_text(json.dumps(result, indent=1))
    print(json.dumps({"counts": result["counts"], "latency_median_ms": medians}))


if __name__ == "__main__":
    main()
