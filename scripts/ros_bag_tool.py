#!/usr/bin/env python3
"""An independent writer and reader of ROS 2 bags for Parallax's bag tests, on the `rosbags`
library (pip install rosbags numpy pillow).

  ros_bag_tool.py write DRIVE BAG [--encoding mono8|bgr8|png|jpeg|yuv422] [--namespace /stereo]
                  [--repeat K] [--bad sizes|info-size] [--odom TOPIC]
      DRIVE is a folder of frame folders as `parallax render --frames` writes them
      (im0.png, im1.png, calib.txt); BAG a new rosbag2 folder (MCAP storage) with
      NS/{left,right}/image_raw (sensor_msgs/Image, or CompressedImage png / jpeg) and
      NS/{left,right}/camera_info per frame, stamped 10 frames a second. --repeat plays the
      drive K times (longer bags); --bad writes a right image one column narrower (sizes)
      or CameraInfo for another image size (info-size); yuv422 is an encoding Parallax
      does not decode. --odom writes DRIVE/poses.txt (TUM) as nav_msgs/Odometry on TOPIC,
      stamped like the frames.

  ros_bag_tool.py read BAG OUT
      Reads every message with rosbags, each type decoded by the definition the bag itself
      embeds (so the schemas are checked too), and writes OUT/counts.json (messages per
      topic, and per frame the disparity's stamp, f, T, min/max disparity, delta_d, frame
      id, valid pixels, the cloud's valid points and size, the grid's size and value
      range) and OUT/disparity_NNN.npy (float32, rows top to bottom).
"""

import argparse
import io
import json
import re
import sys
from pathlib import Path

import numpy as np
from PIL import Image
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

STAMP0_S = 1_700_000_000


def middlebury_calib(path):
    """cam0, cam1 (3x3), baseline in metres and the size from a Middlebury calib.txt."""
    text = path.read_text()

    def matrix(key):
        m = re.search(key + r"=\[([^\]]*)\]", text)
        rows = [r.split() for r in m.group(1).split(";")]
        return np.array(rows, dtype=float)

    def number(key):
        return float(re.search(r"^" + key + r"=(\S+)", text, re.M).group(1))

    return matrix("cam0"), matrix("cam1"), number("baseline") / 1000.0, int(number("width")), int(number("height"))


def camera_info(ts, header, k, p, width, height):
    CameraInfo = ts.types["sensor_msgs/msg/CameraInfo"]
    Roi = ts.types["sensor_msgs/msg/RegionOfInterest"]
    return CameraInfo(
        header=header,
        height=height,
        width=width,
        distortion_model="plumb_bob",
        d=np.zeros(5, dtype=np.float64),
        k=k.reshape(9).astype(np.float64),
        r=np.eye(3).reshape(9),
        p=p.reshape(12).astype(np.float64),
        binning_x=0,
        binning_y=0,
        roi=Roi(x_offset=0, y_offset=0, height=0, width=0, do_rectify=False),
    )


def image_msg(ts, header, grey, encoding):
    h, w = grey.shape
    if encoding == "mono8":
        data, step = grey, w
    elif encoding == "bgr8":
        data, step = np.dstack([grey, grey, grey]), 3 * w
    elif encoding == "yuv422":
        data, step = np.dstack([grey, np.full_like(grey, 128)]), 2 * w
    else:
        raise SystemExit(f"unknown encoding {encoding}")
    Img = ts.types["sensor_msgs/msg/Image"]
    return Img(
        header=header,
        height=h,
        width=w,
        encoding=encoding,
        is_bigendian=0,
        step=step,
        data=np.ascontiguousarray(data).reshape(-1).astype(np.uint8),
    )


def compressed_msg(ts, header, path, fmt):
    Comp = ts.types["sensor_msgs/msg/CompressedImage"]
    if fmt == "png":
        data = path.read_bytes()
    else:
        out = io.BytesIO()
        Image.open(path).convert("L").save(out, format="JPEG", quality=95)
        data = out.getvalue()
    return Comp(header=header, format=fmt, data=np.frombuffer(data, dtype=np.uint8))


def write_odometry(ts, bag, conn, stamp_ns, tum):
    """One TUM pose (t x y z qx qy qz qw, base in odom) as nav_msgs/Odometry."""
    Odometry = ts.types["nav_msgs/msg/Odometry"]
    g = {n: ts.types[f"geometry_msgs/msg/{n}"] for n in ("Point", "Quaternion", "Pose", "PoseWithCovariance", "Twist", "TwistWithCovariance", "Vector3")}
    Header = ts.types["std_msgs/msg/Header"]
    Time = ts.types["builtin_interfaces/msg/Time"]
    _, x, y, z, qx, qy, qz, qw = tum
    pose = g["Pose"](position=g["Point"](x=x, y=y, z=z), orientation=g["Quaternion"](x=qx, y=qy, z=qz, w=qw))
    zero = g["Vector3"](x=0.0, y=0.0, z=0.0)
    msg = Odometry(
        header=Header(stamp=Time(sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9), frame_id="odom"),
        child_frame_id="base_link",
        pose=g["PoseWithCovariance"](pose=pose, covariance=np.zeros(36)),
        twist=g["TwistWithCovariance"](twist=g["Twist"](linear=zero, angular=zero), covariance=np.zeros(36)),
    )
    bag.write(conn, stamp_ns, ts.serialize_cdr(msg, "nav_msgs/msg/Odometry"))


def write(args):
    ts = get_typestore(Stores.ROS2_HUMBLE)
    Header = ts.types["std_msgs/msg/Header"]
    Time = ts.types["builtin_interfaces/msg/Time"]
    frames = sorted(p for p in Path(args.drive).iterdir() if (p / "im0.png").is_file())
    if not frames:
        raise SystemExit(f"{args.drive}: no frame folders")
    ns = args.namespace.rstrip("/")
    compressed = args.encoding in ("png", "jpeg")
    image_type = "sensor_msgs/msg/CompressedImage" if compressed else "sensor_msgs/msg/Image"
    with Writer(args.bag, version=8, storage_plugin=StoragePlugin.MCAP) as bag:
        conns = {
            side: (
                bag.add_connection(f"{ns}/{side}/image_raw", image_type, typestore=ts),
                bag.add_connection(f"{ns}/{side}/camera_info", "sensor_msgs/msg/CameraInfo", typestore=ts),
            )
            for side in ("left", "right")
        }
        odom = None
        poses = []
        if args.odom:
            odom = bag.add_connection(args.odom, "nav_msgs/msg/Odometry", typestore=ts)
            poses = [
                [float(v) for v in line.split()]
                for line in (Path(args.drive) / "poses.txt").read_text().splitlines()
                if line.strip() and not line.startswith("#")
            ]
        i = 0
        for _ in range(args.repeat):
            for frame in frames:
                cam0, cam1, baseline_m, width, height = middlebury_calib(frame / "calib.txt")
                stamp_ns = (STAMP0_S * 10 + i) * 100_000_000
                if odom is not None:
                    write_odometry(ts, bag, odom, stamp_ns, poses[i % len(poses)])
                for side, cam, png in (("left", cam0, "im0.png"), ("right", cam1, "im1.png")):
                    header = Header(
                        stamp=Time(sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9),
                        frame_id=f"stereo_{side}_optical_frame",
                    )
                    p = np.zeros((3, 4))
                    p[:, :3] = cam
                    if side == "right":
                        p[0, 3] = -cam[0, 0] * baseline_m
                    w, h = width, height
                    if args.bad == "info-size":
                        w, h = width * 2, height * 2
                    info = camera_info(ts, header, cam, p, w, h)
                    bag.write(conns[side][1], stamp_ns, ts.serialize_cdr(info, "sensor_msgs/msg/CameraInfo"))
                    if compressed:
                        msg = compressed_msg(ts, header, frame / png, args.encoding)
                    else:
                        grey = np.asarray(Image.open(frame / png).convert("L"))
                        if args.bad == "sizes" and side == "right":
                            grey = np.ascontiguousarray(grey[:, :-1])
                        msg = image_msg(ts, header, grey, args.encoding)
                    bag.write(conns[side][0], stamp_ns, ts.serialize_cdr(msg, image_type))
                i += 1
    print(f"{args.bag}: {i} pairs, {args.encoding}")


def read(args):
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    counts, frames = {}, {}
    with Reader(args.bag) as bag:
        stores = {}
        for c in bag.connections:
            # decode with the definition the bag embeds, not a built-in one
            store = get_typestore(Stores.EMPTY)
            store.register(get_types_from_msg(c.msgdef.data, c.msgtype))
            stores[c.id] = store
        for c, t, raw in bag.messages():
            msg = stores[c.id].deserialize_cdr(raw, c.msgtype)
            counts[c.topic] = counts.get(c.topic, 0) + 1
            stamp = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
            f = frames.setdefault(stamp, {"stamp_ns": stamp, "log_time_ns": t})
            if c.msgtype == "stereo_msgs/msg/DisparityImage":
                im = msg.image
                d = np.frombuffer(bytes(im.data), dtype="<f4").reshape(im.height, im.width)
                f.update(
                    encoding=im.encoding, f=float(msg.f), t=float(msg.t), frame_id=msg.header.frame_id,
                    min_disparity=float(msg.min_disparity), max_disparity=float(msg.max_disparity),
                    delta_d=float(msg.delta_d), width=int(im.width), height=int(im.height),
                    valid=int((d >= msg.min_disparity).sum()),
                )
                f["disparity"] = d
            elif c.msgtype == "sensor_msgs/msg/PointCloud2":
                names = [x.name for x in msg.fields]
                xyz = np.frombuffer(bytes(msg.data), dtype="<f4").reshape(msg.height, msg.width, msg.point_step // 4)[:, :, :3]
                f.update(
                    cloud_fields=names, cloud_width=int(msg.width), cloud_height=int(msg.height),
                    cloud_frame_id=msg.header.frame_id,
                    cloud_valid=int(np.isfinite(xyz).all(axis=2).sum()),
                    cloud_z_median=float(np.nanmedian(xyz[:, :, 2])) if np.isfinite(xyz).any() else None,
                )
            elif c.msgtype == "nav_msgs/msg/OccupancyGrid":
                g = np.asarray(msg.data, dtype=np.int8)
                key = "map" if c.topic == "/terrain/map" else "grid"
                f.update({
                    f"{key}_width": int(msg.info.width), f"{key}_height": int(msg.info.height),
                    f"{key}_resolution": float(msg.info.resolution), f"{key}_frame_id": msg.header.frame_id,
                    f"{key}_cells": int(g.size), f"{key}_min": int(g.min()), f"{key}_max": int(g.max()),
                    f"{key}_known": int((g >= 0).sum()),
                })
    listed = []
    for n, stamp in enumerate(sorted(frames)):
        f = frames[stamp]
        if "disparity" in f:
            np.save(out / f"disparity_{n:03}.npy", f.pop("disparity"))
        listed.append(f)
    (out / "counts.json").write_text(json.dumps({"topics": counts, "frames": listed}, indent=1))
    print(json.dumps(counts))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    w = sub.add_parser("write")
    w.add_argument("drive")
    w.add_argument("bag")
    w.add_argument("--encoding", default="mono8", choices=["mono8", "bgr8", "png", "jpeg", "yuv422"])
    w.add_argument("--namespace", default="/stereo")
    w.add_argument("--repeat", type=int, default=1)
    w.add_argument("--bad", choices=["sizes", "info-size"])
    w.add_argument("--odom", help="also write DRIVE/poses.txt as nav_msgs/Odometry on this topic")
    r = sub.add_parser("read")
    r.add_argument("bag")
    r.add_argument("out")
    args = ap.parse_args()
    write(args) if args.cmd == "write" else read(args)


if __name__ == "__main__":
    sys.exit(main())
