"""PointCloud2 unpacking: types, endianness, row padding, checked lengths, clear rejections."""

from __future__ import annotations

import numpy as np
import pytest

from ssmcheck.errors import InputError
from ssmcheck.logs import open_recording

from .logwriter import PANDA, Spec, cell, human_points, write_log


def first_points(tmp_path, **cloud_kwargs):
    path = write_log(tmp_path / "c.mcap", Spec(duration=0.5, cloud_kwargs=cloud_kwargs))
    rec = open_recording([path], cell(), PANDA, [False] * 7)
    return list(rec.cycles())[0]


@pytest.mark.parametrize(
    "kw",
    [
        {"xyz_type": 7},
        {"xyz_type": 8},
        {"big_endian": True},
        {"big_endian": True, "xyz_type": 8},
        {"row_pad": 5, "height": 4},
        {"label_type": 1},
        {"label_type": 2},
        {"label_type": 3},
        {"label_type": 5},
        {"label_type": 6},
        {"row_pad": 3, "height": 2, "big_endian": True},
    ],
)
@pytest.mark.req("SSM-REQ-059")
def test_layouts_decode_to_same_points(tmp_path, kw):
    c = first_points(tmp_path, **kw)
    xyz, label = human_points(0.0)
    tol = 1e-12 if kw.get("xyz_type") == 8 else 1e-6
    assert c.points.shape == (40, 3) and np.abs(c.points - xyz).max() < tol
    names = cell().region_names()
    assert [names[r] for r in c.region] == ["skull_forehead" if v == 0 else "upper_arm" for v in label]


def _mutated_log(tmp_path, mutate):
    """A log whose first cloud message is altered by mutate(msg dict)."""
    import mcap_ros2.writer as w2

    from .logwriter import POINT_CLOUD2_DEF, T0, cloud_msg

    path = tmp_path / "m.mcap"
    xyz, label = human_points(0.0)
    msg = cloud_msg(T0, "panda_link0", xyz, label)
    mutate(msg)
    wr = w2.Writer(str(path))
    pc = wr.register_msgdef("sensor_msgs/msg/PointCloud2", POINT_CLOUD2_DEF)
    from .logwriter import JOINT_STATE_DEF

    js = wr.register_msgdef("sensor_msgs/msg/JointState", JOINT_STATE_DEF)
    wr.write_message(
        "/joint_states",
        js,
        {
            "header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""},
            "name": PANDA,
            "position": [0.0] * 7,
            "velocity": [],
            "effort": [],
        },
        log_time=T0,
    )
    wr.write_message("/human/points", pc, msg, log_time=T0)
    wr.finish()
    return path


@pytest.mark.parametrize(
    "mutate,match",
    [
        (lambda m: m.update(data=m["data"][:-1]), "cloud data has .* bytes, its layout needs"),
        (lambda m: m.update(width=10**8, row_step=17 * 10**8), "its layout needs"),
        (lambda m: m["fields"][0].update(count=3), "count 3"),
        (lambda m: m["fields"][3].update(datatype=7), "'label' must be an integer"),
        (lambda m: m["fields"][0].update(datatype=5), "'x' must be a float"),
        (lambda m: m.update(fields=m["fields"][:3]), "no 'label' field"),
        (lambda m: m.update(fields=m["fields"][1:]), "no field"),
        (lambda m: m["fields"][2].update(offset=100), "does not fit point_step"),
        (lambda m: m.update(row_step=3), "row_step"),
    ],
)
@pytest.mark.req("SSM-REQ-059")
def test_bad_layouts_rejected(tmp_path, mutate, match):
    path = _mutated_log(tmp_path, mutate)
    rec = open_recording([path], cell(command=False), PANDA, [False] * 7)
    with pytest.raises(InputError, match=match):
        list(rec.cycles())


@pytest.mark.req("SSM-REQ-056")
def test_empty_cloud_is_normal_cycle(tmp_path):
    def empty(m):
        m.update(width=0, data=b"")

    path = _mutated_log(tmp_path, empty)
    rec = open_recording([path], cell(command=False), PANDA, [False] * 7)
    cycles = list(rec.cycles())
    assert len(cycles) == 1 and cycles[0].points.shape == (0, 3) and cycles[0].n_dropped == 0
