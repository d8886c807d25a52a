"""Unit checks of the audit's small typed pieces against hand computations."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ssmcheck.audit.evaluate import is_violation, tool_metric
from ssmcheck.audit.rows import binding_geometry
from ssmcheck.audit.summarise import exit_status
from ssmcheck.status import ExitStatus


@given(st.booleans(), st.integers(0, 5), st.integers(0, 5))
def test_exit_status_precedence(damaged, violations, unverifiable):
    # CONTRACT §1: damage (2) before violations (1) before unverifiable (3), else 0
    expected = 2 if damaged else 1 if violations else 3 if unverifiable else 0
    status = exit_status(damaged, violations, unverifiable)
    assert isinstance(status, ExitStatus) and status == expected


@pytest.mark.parametrize("close_range, pfl", [(False, 2.0 - 0.5 / 0.5), (True, 2.0)])
def test_binding_geometry_by_hand(close_range, pfl):
    # segment (0,0,0)-(1,0,0) at s* = 0.25 -> (0.25, 0, 0); the point 0.3 m up y and 0.4 m up z
    state = SimpleNamespace(r_a=np.array([[0.0, 0.0, 0.0]]), r_b=np.array([[1.0, 0.0, 0.0]]))
    ref = SimpleNamespace(segment=0, point=1, s_star=0.25, allowed_speed=2.0, close_range=close_range)
    points = np.array([[9.0, 9.0, 9.0], [0.25, 0.3, 0.4]])
    geo = binding_geometry(state, points, ref, stopping_time=0.5)  # type: ignore[arg-type]
    np.testing.assert_allclose(geo.link_xyz, [0.25, 0.0, 0.0])
    np.testing.assert_allclose(geo.point_xyz, [0.25, 0.3, 0.4])
    assert geo.distance == pytest.approx(0.5)
    assert geo.pfl_speed == pytest.approx(pfl)
    points[1] = 0.0  # the geometry holds a copy, not a view of the cloud
    assert geo.point_xyz[1] == pytest.approx(0.3)


def test_tool_metric_by_hand():
    pts = np.array([[1.0, 0.0, 0.0], [0.0, 0.6, 0.8]])  # both 1 m away; the first is nearest (ties: first)
    out = tool_metric(pts, np.zeros(3), np.array([0.0, 0.3, 0.4]))
    assert out is not None and out.distance == pytest.approx(1.0) and out.speed == pytest.approx(0.0)
    out = tool_metric(pts[1:], np.zeros(3), np.array([0.0, 0.3, 0.4]))
    assert out is not None and out.speed == pytest.approx(0.5)  # n = (0, 0.6, 0.8)
    assert tool_metric(pts[:0], np.zeros(3), np.ones(3)) is None
    assert tool_metric(pts, None, None) is None


def test_violation_tolerance():
    assert not is_violation(1.0 + 1e-10) and is_violation(1.0 + 1e-8) and is_violation(float("inf"))
    assert not is_violation(float("nan"))


def test_assumptions_state_velocity_from_positions_and_each_limit_excess():
    from types import SimpleNamespace

    from ssmcheck.audit.assumptions import assumptions
    from ssmcheck.config import parse_config
    from ssmcheck.logs.plausibility import LimitExcess
    from ssmcheck.logs.types import RecordingInfo

    data = {
        "robot": {"builtin": "panda"},
        "topics": {"joint_states": "/js", "human_cloud": "/pc"},
        "safety": {"stopping_time": 0.25, "velocity_from_positions": True},
        "labels": {"0": "hand"},
    }
    info = RecordingInfo(name="x")
    info.limit_excesses = {
        "panda_joint4": LimitExcess(0.05, -0.02, -0.0698, 1_700_000_000_500_000_000, "rad")
    }
    lines = assumptions(parse_config(data), SimpleNamespace(assumptions=[]), info)  # type: ignore[arg-type]
    assert any("central difference of the logged positions" in a for a in lines)
    (excess,) = [a for a in lines if "outside its URDF limit" in a]
    assert excess.startswith("joint panda_joint4 lies outside its URDF limit by up to 0.05 rad")
    assert "at stamp 1700000000.500000000 s" in excess
    no_vfp = parse_config({**data, "safety": {"stopping_time": 0.25}})
    assert not any(
        "central difference" in a
        for a in assumptions(no_vfp, SimpleNamespace(assumptions=[]), RecordingInfo(name="x"))
    )  # type: ignore[arg-type]


def test_a_failed_bag_directory_lists_every_file_with_its_hash(tmp_path):
    """An unreadable rosbag2 sqlite3 bag still records its files as evidence (not only *.mcap)."""
    import hashlib

    from ssmcheck.audit import failed_result

    bag = tmp_path / "bag"
    bag.mkdir()
    (bag / "metadata.yaml").write_text("rosbag2_bagfile_information: {}\n")
    (bag / "bag_0.db3").write_bytes(b"not sqlite")
    result = failed_result([bag], None, None, "input damaged")  # type: ignore[arg-type]
    got = {f.path.name: f.sha256 for f in result.info.files}
    assert got == {
        n: hashlib.sha256((bag / n).read_bytes()).hexdigest() for n in ("bag_0.db3", "metadata.yaml")
    }
