"""The simulated log is a ROS 2 MCAP as `ros2 bag record` writes it (CONTRACT §3)."""

from __future__ import annotations

import numpy as np
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from ssmcheck.config import load_config
from ssmcheck.simulate import SimSpec, simulate


def _messages(path):
    with open(path, "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()], validate_crcs=True)
        return [
            (ch.topic, sch.name, sch.data.decode(), m, msg)
            for sch, ch, m, msg in reader.iter_decoded_messages(log_time_order=True)
        ]


def test_topics_types_rates_and_frames(short_run):
    msgs = _messages(short_run.mcap)
    by_topic: dict[str, list] = {}
    for topic, schema, text, raw, msg in msgs:
        by_topic.setdefault(topic, []).append((schema, text, raw, msg))
    assert set(by_topic) == {
        "/joint_states",
        "/joint_command",
        "/human/points",
        "/tf_static",
        "/safety/scaling",
    }
    assert msgs[0][0] == "/tf_static" and len(by_topic["/tf_static"]) == 1
    tf = by_topic["/tf_static"][0][3].transforms[0]
    assert tf.header.frame_id == "panda_link0" and tf.child_frame_id == "camera"
    js = by_topic["/joint_states"]
    assert js[0][0] == "sensor_msgs/msg/JointState"
    assert "MSG: std_msgs/Header" in js[0][1] and "MSG: builtin_interfaces/Time" in js[0][1]
    stamps = np.array([m.header.stamp.sec * 1e9 + m.header.stamp.nanosec for *_, m in js])
    assert np.all(np.diff(stamps) > 0) and 1e9 / np.max(np.diff(stamps)) >= 100
    first = js[0][3]
    assert list(first.name)[:7] == [f"panda_joint{i}" for i in range(1, 8)]
    assert len(first.position) == len(first.velocity) == len(first.name) and list(first.effort) == []
    clouds = by_topic["/human/points"]
    assert clouds[0][0] == "sensor_msgs/msg/PointCloud2" and "MSG: sensor_msgs/PointField" in clouds[0][1]
    cstamps = np.array([m.header.stamp.sec * 1e9 + m.header.stamp.nanosec for *_, m in clouds])
    assert 10 <= 1e9 / np.mean(np.diff(cstamps)) <= 30
    c = clouds[5][3]
    assert c.header.frame_id == "camera"
    assert [f.name for f in c.fields] == ["x", "y", "z", "label"] and c.fields[3].datatype == 2
    assert by_topic["/safety/scaling"][0][0] == "std_msgs/msg/Float64"


def test_cloud_density_labels_and_cell(short_run):
    """Full density: ~4,000-6,500 points (2-3 % of 512x424); labels all map to regions."""
    assert 4000 <= short_run.points_per_cloud <= 6500
    cfg = load_config(short_run.toml)
    assert cfg.robot.builtin == "panda" and cfg.safety.stopping_time == 0.3
    labels = set()
    for topic, _, _, _, msg in _messages(short_run.mcap):
        if topic == "/human/points":
            dt = np.dtype(
                {"names": ["label"], "formats": ["u1"], "offsets": [12], "itemsize": msg.point_step}
            )
            labels |= set(np.unique(np.frombuffer(msg.data, dtype=dt)["label"]).tolist())
    assert labels <= set(cfg.labels) and {"hand", "chest", "face", "lower_arm"} <= {
        cfg.labels[i] for i in labels
    }


def test_deterministic_for_a_seed(sim_dir):
    spec = SimSpec(scenario="intrusion", seed=5, duration=1.0, cloud_rate=10.0, decimation=4)
    a = simulate(spec, sim_dir / "a.mcap").mcap.read_bytes()
    b = simulate(spec, sim_dir / "b.mcap").mcap.read_bytes()
    c = simulate(
        SimSpec(scenario="intrusion", seed=6, duration=1.0, cloud_rate=10.0, decimation=4), sim_dir / "c.mcap"
    ).mcap.read_bytes()
    assert a == b and a != c
