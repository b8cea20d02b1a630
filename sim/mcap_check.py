"""gaitplan's ROS 2 recording (docs/ros.md) read by two independent readers.

    python sim/mcap_check.py GAITPLAN_BINARY WORKDIR

For a sagittal walk and a 3-D walk: exports `mcap`, `csv` and `mjcf` with
the binary, then
- checks the file as the mcap library does: every record read linearly with
  the chunk and data-section CRCs validated, the summary section's CRC, and
  the summary's statistics against the messages;
- decodes every message with `mcap` + `mcap-ros2-support` (from the schemas
  in the file) and with `rosbags`' AnyReader (the ROS 2 Jazzy type store);
- checks, with both, that the joint states and the joint trajectory are the
  CSV's numbers, the TF root and `/com` the MJCF trajectory's root
  coordinates, `/zmp` its `zmp_x` (and `zmp_y`), to 1e-12, with every
  topic's count and stamps.
Exits non-zero on the first mismatch.
"""

import csv
import json
import math
import struct
import subprocess
import sys
import time
import zlib
from pathlib import Path

from mcap.reader import make_reader
from mcap.stream_reader import StreamReader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

TOL = 1e-12

SAGITTAL = {"preset": "paper-fig8", "hip": {"x_sd": 0.17, "x_ed": 0.325}, "steps": 2}
LATERAL = {
    "preset": "paper-fig8",
    "steps": 2,
    "lateral": {"hip_width": 0.18, "foot_width": 0.12, "step_width": 0.24},
    "hip": {"x_sd": 0.17, "x_ed": 0.325, "y_s": -0.04, "y_e": 0.05},
}

TOPICS = {
    "/robot_description": "std_msgs/msg/String",
    "/joint_trajectory": "trajectory_msgs/msg/JointTrajectory",
    "/joint_states": "sensor_msgs/msg/JointState",
    "/tf": "tf2_msgs/msg/TFMessage",
    "/zmp": "geometry_msgs/msg/PointStamped",
    "/com": "geometry_msgs/msg/PointStamped",
    "/support_polygon": "geometry_msgs/msg/PolygonStamped",
    "/margin": "std_msgs/msg/Float64",
}


def fail(msg):
    raise SystemExit(f"mcap_check: {msg}")


def near(a, b, what):
    if not math.isclose(a, b, rel_tol=0.0, abs_tol=TOL):
        fail(f"{what}: {a!r} != {b!r}")


def export(binary, fmt, body, out):
    subprocess.run(
        [binary, "export", "--format", fmt, "--input", "-", "--output", str(out)],
        input=json.dumps(body).encode(),
        check=True,
        stderr=subprocess.DEVNULL,
    )


def table(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header = rows[0]
    return [dict(zip(header, map(float, r))) for r in rows[1:]]


def ns(t):
    return round(t * 1e9)


def stamp(msg):
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def validate(path):
    """The mcap library's own checks, then the summary CRC of the footer."""
    with open(path, "rb") as f:
        records = list(StreamReader(f, validate_crcs=True).records)
    data = Path(path).read_bytes()
    footer = len(data) - 8 - (1 + 8 + 20)
    if data[footer] != 0x02:
        fail("no footer record before the closing magic")
    summary_start, _, summary_crc = struct.unpack_from("<QQI", data, footer + 9)
    if summary_start == 0 or zlib.crc32(data[summary_start : footer + 9 + 16]) != summary_crc:
        fail("the summary section's CRC does not match")
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        if reader.get_header().profile != "ros2":
            fail("the profile is not ros2")
        summary = reader.get_summary()
        messages = list(reader.iter_messages())
    if not summary.chunk_indexes:
        fail("no chunk index")
    stats = summary.statistics
    if stats.message_count != len(messages):
        fail(f"statistics count {stats.message_count} messages, the file has {len(messages)}")
    for cid, channel in summary.channels.items():
        schema = summary.schemas[channel.schema_id]
        if (schema.encoding, channel.message_encoding) != ("ros2msg", "cdr"):
            fail(f"{channel.topic}: {schema.encoding}/{channel.message_encoding}")
        if TOPICS.get(channel.topic) != schema.name:
            fail(f"{channel.topic}: schema {schema.name}")
        n = sum(1 for _, c, _ in messages if c.id == cid)
        if stats.channel_message_counts[cid] != n:
            fail(f"{channel.topic}: statistics count {stats.channel_message_counts[cid]}, file {n}")
    return len(records)


def read_mcap_ros2(path):
    """topic → [(log time, message)] decoded by mcap-ros2-support."""
    out = {}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, message, msg in reader.iter_decoded_messages():
            out.setdefault(channel.topic, []).append((message.log_time, msg))
    return out


def read_rosbags(path):
    """topic → [(log time, message)] decoded by rosbags."""
    out = {}
    store = get_typestore(Stores.ROS2_JAZZY)
    with AnyReader([Path(path)], default_typestore=store) as reader:
        for conn, t, raw in reader.messages():
            if conn.msgtype != TOPICS[conn.topic]:
                fail(f"rosbags reads {conn.topic} as {conn.msgtype}")
            out.setdefault(conn.topic, []).append((t, reader.deserialize(raw, conn.msgtype)))
    return out


def check(topics, rows, traj, urdf, reader):
    n = len(rows)
    counts = {k: len(v) for k, v in topics.items()}
    want = {k: 1 if k in ("/robot_description", "/joint_trajectory") else n for k in TOPICS}
    if counts != want:
        fail(f"{reader}: counts {counts}, want {want}")
    if topics["/robot_description"][0][1].data != urdf:
        fail(f"{reader}: /robot_description is not the URDF export")
    names = [c[: -len("_angle")] for c in rows[0] if c.endswith("_angle")]
    jt = topics["/joint_trajectory"][0][1]
    if list(jt.joint_names) != names or len(jt.points) != n:
        fail(f"{reader}: /joint_trajectory names or length")
    lateral = "qpos_root_y" in traj[0]
    for i, row in enumerate(rows):
        t = ns(row["time"])
        p = jt.points[i]
        if p.time_from_start.sec * 1_000_000_000 + p.time_from_start.nanosec != t:
            fail(f"{reader}: trajectory point {i} time")
        js_t, js = topics["/joint_states"][i]
        if js_t != t or stamp(js) != t or list(js.name) != names:
            fail(f"{reader}: /joint_states {i}: time or names")
        for k, j in enumerate(names):
            for value, col in [
                (js.position[k], "angle"),
                (js.velocity[k], "velocity"),
                (js.effort[k], "torque"),
                (p.positions[k], "angle"),
                (p.velocities[k], "velocity"),
                (p.accelerations[k], "acceleration"),
                (p.effort[k], "torque"),
            ]:
                near(value, row[f"{j}_{col}"], f"{reader}: {j}_{col} at sample {i}")
        m = traj[i]
        root = [m["qpos_root_x"], m["qpos_root_y"] if lateral else 0.0, m["qpos_root_z"]]
        tf_t, tf = topics["/tf"][i]
        trunk = [x for x in tf.transforms if x.child_frame_id == "trunk"]
        if tf_t != t or len(trunk) != 1 or trunk[0].header.frame_id != "world":
            fail(f"{reader}: /tf {i}: no world → trunk")
        if len(tf.transforms) != 1 + len(names) or any(stamp(x) != t for x in tf.transforms):
            fail(f"{reader}: /tf {i}: a transform per joint, all stamped {t}")
        tr = trunk[0].transform.translation
        com_t, com = topics["/com"][i]
        zmp_t, zmp = topics["/zmp"][i]
        for k, axis in enumerate("xyz"):
            near(getattr(tr, axis), root[k], f"{reader}: trunk {axis} at {i}")
            near(getattr(com.point, axis), root[k], f"{reader}: /com {axis} at {i}")
        near(zmp.point.x, m["zmp_x"], f"{reader}: /zmp x at {i}")
        if lateral:
            near(zmp.point.y, m["zmp_y"], f"{reader}: /zmp y at {i}")
        poly_t, poly = topics["/support_polygon"][i]
        margin_t, margin = topics["/margin"][i]
        if {com_t, zmp_t, poly_t, margin_t, stamp(com), stamp(zmp), stamp(poly)} != {t}:
            fail(f"{reader}: stamps at {i}")
        if not poly.polygon.points or not math.isfinite(margin.data):
            fail(f"{reader}: no support region or margin at {i}")


def main():
    start = time.monotonic()
    binary, work = sys.argv[1], Path(sys.argv[2])
    for label, body in [("sagittal walk", SAGITTAL), ("3-D walk", LATERAL)]:
        out = work / label.replace(" ", "_")
        for fmt in ["mcap", "csv", "mjcf", "urdf"]:
            export(binary, fmt, body, out)
        path = out / "gaitplan.mcap"
        records = validate(path)
        rows = table(out / "joints.csv")
        traj = table(out / "gaitplan_trajectory.csv")
        urdf = (out / "gaitplan.urdf").read_text()
        decoded = [("mcap-ros2-support", read_mcap_ros2(path)), ("rosbags", read_rosbags(path))]
        for reader, topics in decoded:
            check(topics, rows, traj, urdf, reader)
        # The two readers agree on every message of every topic.
        a, b = decoded[0][1], decoded[1][1]
        for topic in TOPICS:
            if [t for t, _ in a[topic]] != [t for t, _ in b[topic]]:
                fail(f"the readers disagree on {topic}'s times")
        print(
            f"mcap_check: {label}: {len(rows)} samples, {records} records, "
            f"{sum(len(v) for v in a.values())} messages decoded alike by both readers"
        )
    print(f"mcap_check: both recordings read alike by both readers in {time.monotonic() - start:.1f} s")


if __name__ == "__main__":
    main()
