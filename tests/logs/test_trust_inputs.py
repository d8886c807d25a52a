"""Input strictness of the log readers (CONTRACT §3): PointField layouts, far points, /tf_static."""

from __future__ import annotations

import numpy as np
import pytest

from ssmcheck.errors import InputError
from ssmcheck.logs import open_recording
from ssmcheck.logs.pointcloud import MAX_RANGE_M

from .logwriter import PANDA, T0, TF_DEF, Spec, cell, human_points, quat_about_y, tf_msg, write_log
from .test_pointcloud import _mutated_log


def _at(offsets):
    def mutate(m):
        for f, off in zip(m["fields"], offsets):
            f["offset"] = off

    return mutate


@pytest.mark.parametrize(
    "offsets,match",
    [
        ((0, 0, 0, 12), r"PointFields 'x' \(bytes 0..3\) and 'y' \(bytes 0..3\) overlap"),
        ((0, 4, 8, 10), r"PointFields 'z' \(bytes 8..11\) and 'label' \(bytes 10..11\) overlap"),
        ((0, 2, 8, 12), r"PointFields 'x' \(bytes 0..3\) and 'y' \(bytes 2..5\) overlap"),
    ],
)
def test_overlapping_point_fields_are_input_errors(tmp_path, offsets, match):
    path = _mutated_log(tmp_path, _at(offsets))
    rec = open_recording([path], cell(command=False), PANDA, [False] * 7)
    with pytest.raises(InputError, match=match) as err:
        list(rec.cycles())
    assert err.value.one_line().startswith("input error: ")


def test_an_extra_field_overlapping_x_is_an_input_error(tmp_path):
    def mutate(m):
        m["fields"].append({"name": "intensity", "offset": 2, "datatype": 7, "count": 1})

    path = _mutated_log(tmp_path, mutate)
    rec = open_recording([path], cell(command=False), PANDA, [False] * 7)
    with pytest.raises(InputError, match="'x' .* and 'intensity' .* overlap"):
        list(rec.cycles())


def test_a_field_past_point_step_is_an_input_error(tmp_path):
    def mutate(m):
        m["fields"][3]["offset"] = m["point_step"] - 1  # a 2-byte label over the end

    path = _mutated_log(tmp_path, mutate)
    rec = open_recording([path], cell(command=False), PANDA, [False] * 7)
    with pytest.raises(InputError, match="does not fit point_step"):
        list(rec.cycles())


@pytest.mark.parametrize("far", [1e160, 1.7e308, -1.7e308, MAX_RANGE_M * 1.0001, 3e38])
def test_points_beyond_1_km_are_dropped_and_counted(tmp_path, far):
    from .logwriter import cloud_msg

    xyz, label = human_points(0.0)
    xyz = xyz.copy()
    xyz[5] = (far, 0.0, 0.0)
    xyz[6] = (600.0, 600.0, 600.0)  # 1039 m away: dropped too
    xyz[7] = (0.0, 999.0, 0.0)  # kept
    xyz_type = 8 if abs(far) > 3.4e38 else 7

    def mutate(m):
        m.update(cloud_msg(T0, "panda_link0", xyz, label, xyz_type=xyz_type))

    path = _mutated_log(tmp_path, mutate)
    rec = open_recording([path], cell(command=False), PANDA, [False] * 7)
    (c,) = list(rec.cycles())
    assert c.n_dropped == 2 and len(c.points) == 38
    assert np.all(np.isfinite(c.points)) and np.max(np.linalg.norm(c.points, axis=1)) == pytest.approx(999.0)


def _tf_log(tmp_path, second_translation):
    from mcap_ros2.writer import Writer

    path = tmp_path / "tf.mcap"
    wr = Writer(str(path))
    spec = Spec(duration=0.5, camera_frame="camera")
    tf = wr.register_msgdef("tf2_msgs/msg/TFMessage", TF_DEF)
    msg = tf_msg(spec.base, "camera", second_translation, quat_about_y(0.7))
    wr.write_message("/tf_static", tf, msg, log_time=T0 + 300_000_000)
    write_log(path, spec, writer=wr)
    wr.finish()
    return path


def test_a_tf_static_that_changes_is_an_input_error_naming_both_poses(tmp_path):
    path = _tf_log(tmp_path, (1.2, -0.3, 1.6))
    rec = open_recording([path], cell(), PANDA, [False] * 7)
    with pytest.raises(InputError) as err:
        list(rec.cycles())
    line = err.value.one_line()
    assert line.startswith(f"input error: {path}: /tf_static: static transform of 'camera' changes")
    assert "first in 'panda_link0' translation [1.2, -0.3, 1.5] m" in line
    assert "later in 'panda_link0' translation [1.2, -0.3, 1.6] m" in line


def test_a_tf_static_repeated_unchanged_is_fine(tmp_path):
    path = _tf_log(tmp_path, (1.2, -0.3, 1.5))
    rec = open_recording([path], cell(), PANDA, [False] * 7)
    assert len(list(rec.cycles())) == 6
