"""Input strictness of the log readers (CONTRACT §3): PointField layouts, far points, /tf_static."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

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


@pytest.mark.req("SSM-REQ-085")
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


@pytest.mark.req("SSM-REQ-084")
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


@pytest.mark.req("SSM-REQ-085")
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
    assert sum("cloud" in c.event for c in rec.cycles()) == 6  # every cloud checked, none refused


@pytest.mark.req("SSM-REQ-084")
@settings(max_examples=200, deadline=None)
@given(
    hnp.arrays(
        np.float64,
        st.tuples(st.integers(1, 40), st.just(3)),
        elements=st.one_of(
            st.floats(allow_nan=False, allow_infinity=False),
            st.sampled_from(
                [1.7976931348623157e308, -1.7976931348623157e308, 1e160, 5e-324, 999.999, 1000.001]
            ),
        ),
    )
)
def test_any_finite_float64_cloud_decodes_to_finite_points_within_1_km(xyz):
    """Random finite clouds (up to the float64 limits): what survives is finite and within
    1 km, and every point within 1 km survives unchanged (checked in exact arithmetic)."""
    from fractions import Fraction

    from ssmcheck.logs.pointcloud import Layout, unpack

    layout = Layout({"x": (0, "f8"), "y": (8, "f8"), "z": (16, "f8")}, 24, len(xyz), 1, 24 * len(xyz), False)
    got, _ = unpack(None, None, layout, np.ascontiguousarray(xyz).tobytes())  # type: ignore[arg-type]
    exact_sq = [sum(Fraction(float(v)) ** 2 for v in p) for p in xyz]
    r2 = Fraction(MAX_RANGE_M) ** 2
    inside = np.array([s <= r2 for s in exact_sq])
    kept = np.all(np.isfinite(got), axis=1)
    # the float64 test x^2+y^2+z^2 > 1e6 may round at the boundary: allow 1 ulp-level ties only
    near = np.array([abs(s - r2) <= Fraction(1, 10**6) for s in exact_sq])
    assert np.array_equal(kept[~near], inside[~near])
    np.testing.assert_array_equal(got[kept & inside], xyz[kept & inside])
    assert np.all(np.abs(got[kept]) <= MAX_RANGE_M + 1e-6)
