"""What every corpus case must give: exit status and a fragment of its message.

``CASES[name] = Expect(...)``; the inputs of each case come from make_corpus.py (same names).

- exit 2: every fragment must be on stderr (one line, naming the file and the cause).
- exit 3 / 1: every fragment must be in the verdict JSON's unverifiable reasons (the message
  of an unverifiable stretch), since nothing is printed as an error.
- ``{log}`` / ``{config}`` stand for the case's log / configuration file name.
- salvage: a damaged file whose readable part holds cycles: the verdict must count them.
- subprocess: also run through a real ``python -m ssmcheck`` process (time and peak RSS).

No case may expect 0: each is damaged, hostile or not fully verifiable.
"""

from __future__ import annotations

from dataclasses import dataclass

from .make_corpus import CONFIG_EDITS, N_TRUNCATIONS
from .manifest_trust import trust_expectations


@dataclass(frozen=True)
class Expect:
    """Expected exit status, message fragments, salvage and subprocess flags of one case."""

    exit: int
    message: tuple[str, ...]
    salvage: bool = False
    subprocess: bool = False
    violations: bool = False


DAMAGED = ("{log}", "input damaged")
LOG_ERROR = ("{log}",)
CFG = ("{config}",)

CASES: dict[str, Expect] = {
    # ---- truncation at 20 offsets
    "trunc_magic": Expect(2, ("{log}", "not an MCAP file")),
    "trunc_after_magic": Expect(2, ("{log}", "/joint_states", "topic not found", "file is damaged")),
    "trunc_in_header": Expect(2, ("{log}", "topic not found", "file truncated")),
    "trunc_chunk0_head": Expect(2, ("{log}", "topic not found", "file truncated")),
    **{
        f"trunc_mid_{i:02d}": Expect(2, DAMAGED + ("file truncated",), salvage=True, subprocess=i == 6)
        for i in range(N_TRUNCATIONS - 8)
    },
    "trunc_summary_in": Expect(2, DAMAGED + ("no valid summary/footer",), salvage=True),
    "trunc_summary_mid": Expect(2, DAMAGED + ("no valid summary/footer",), salvage=True),
    "trunc_footer": Expect(2, DAMAGED + ("no valid summary/footer",), salvage=True),
    "trunc_closing_magic": Expect(2, DAMAGED + ("no closing magic",), salvage=True),
    # ---- bit flips (plain = uncompressed chunks: only the CRC can see a flip in the data)
    "flip_chunk_data_plain": Expect(
        2, DAMAGED + ("chunk at byte", "CRC check failed"), salvage=True, subprocess=True
    ),
    "flip_chunk_crc_plain": Expect(2, DAMAGED + ("chunk at byte", "CRC check failed"), salvage=True),
    "flip_chunk_start_time": Expect(2, DAMAGED + ("chunk at byte", "does not match its index"), salvage=True),
    "flip_chunk_length": Expect(2, DAMAGED + ("chunk at byte", "does not match its index"), salvage=True),
    "flip_chunk_zstd": Expect(2, DAMAGED + ("chunk at byte",), salvage=True),
    "flip_last_chunk_zstd": Expect(2, DAMAGED + ("chunk at byte",), salvage=True),
    "flip_summary_schema": Expect(2, DAMAGED + ("summary CRC mismatch",), salvage=True),
    "flip_summary_end": Expect(2, DAMAGED + ("summary CRC mismatch",), salvage=True),
    "flip_footer_offset": Expect(2, DAMAGED + ("no valid summary/footer",), salvage=True),
    "flip_closing_magic": Expect(2, DAMAGED + ("no closing magic",), salvage=True),
    "no_summary": Expect(2, DAMAGED + ("no valid summary/footer",), salvage=True),
    # ---- not MCAP at all
    "zero_length": Expect(2, ("{log}", "not an MCAP file"), subprocess=True),
    "text_file": Expect(2, ("{log}", "not an MCAP file")),
    "random_bytes": Expect(2, ("{log}", "not an MCAP file")),
    "lfs_pointer": Expect(2, ("{log}", "Git LFS pointer")),
    "magic_only": Expect(2, ("{log}", "topic not found", "file is damaged")),
    "magic_then_garbage": Expect(2, ("{log}", "topic not found", "file is damaged")),
    "empty_directory": Expect(2, ("empty_bag", "neither metadata.yaml nor .mcap")),
    "bag_missing_split": Expect(2, ("metadata.yaml", "bag_0.mcap", "missing")),
    "bag_bad_metadata": Expect(2, ("metadata.yaml", "invalid ROS 2 bag metadata")),
    # ---- unknown schema / message encodings, undecodable messages
    "cloud_ros1": Expect(2, ("{log}", "/human/points", "unsupported message type", "'ros1'")),
    "cloud_wrong_type": Expect(2, ("{log}", "/human/points", "unsupported message type", "Image")),
    "states_unknown_encoding": Expect(
        2, ("{log}", "/joint_states", "unsupported message type", "flatbuffer")
    ),
    "cdr_schema_not_ros2msg": Expect(2, ("{log}", "/joint_states", "no ros2msg schema")),
    "bad_msgdef": Expect(2, ("{log}", "/joint_states", "cannot parse the message definition")),
    "cdr_truncated_payload": Expect(2, ("{log}", "/joint_command", "cannot decode CDR message")),
    # ---- PointCloud2 layouts that do not add up (checked before anything is allocated)
    "cloud_width_too_big": Expect(
        2, ("{log}", "/human/points", "cloud data has 51 bytes, its layout needs 68")
    ),
    "cloud_height_too_big": Expect(2, ("{log}", "/human/points", "its layout needs 102")),
    "cloud_claims_1e9_points": Expect(2, ("{log}", "/human/points", "width 1000000000"), subprocess=True),
    "cloud_1e9_grid": Expect(2, ("{log}", "/human/points", "its layout needs 17000240193")),
    "cloud_1e9_rows": Expect(2, ("{log}", "/human/points", "height 1000000000"), subprocess=True),
    "cloud_row_step_short": Expect(2, ("{log}", "/human/points", "row_step 50 < width 3")),
    "cloud_point_step_short": Expect(2, ("{log}", "/human/points", "does not fit point_step 8")),
    "cloud_point_step_zero": Expect(2, ("{log}", "/human/points", "does not fit point_step 0")),
    "cloud_data_short": Expect(2, ("{log}", "/human/points", "cloud data has 46 bytes")),
    "cloud_zero_height_with_data": Expect(2, ("{log}", "/human/points", "= 0 points")),
    "cloud_zero_width_with_data": Expect(2, ("{log}", "/human/points", "= 0 points")),
    "cloud_no_label_field": Expect(2, ("{log}", "/human/points", "no 'label' field")),
    "cloud_no_z_field": Expect(2, ("{log}", "/human/points", "no field(s) z")),
    "cloud_label_float": Expect(2, ("{log}", "/human/points", "'label' must be an integer type")),
    "cloud_xyz_integer": Expect(2, ("{log}", "/human/points", "'x' must be a float type")),
    "cloud_unknown_datatype": Expect(2, ("{log}", "/human/points", "unknown datatype 42")),
    "cloud_field_count_3": Expect(2, ("{log}", "/human/points", "count 3")),
    "cloud_field_offset_outside": Expect(2, ("{log}", "/human/points", "offset 4000")),
    "cloud_duplicate_field": Expect(2, ("{log}", "/human/points", "appears twice")),
    # ---- labels
    "cloud_label_unmapped": Expect(2, ("{log}", "/human/points", "unmapped label 7")),
    "cloud_label_negative": Expect(2, ("{log}", "/human/points", "unmapped label -1")),
    # ---- non-finite values: NaN points are dropped; a cloud with no finite point is unverifiable
    "cloud_all_nan": Expect(3, ("all 3 cloud points dropped (3 non-finite)",)),
    "cloud_all_inf": Expect(3, ("all 3 cloud points dropped (3 non-finite)",)),
    "state_nan_position": Expect(3, ("non-finite joint position on /joint_states",)),
    "state_inf_position": Expect(3, ("non-finite joint position on /joint_states",)),
    "state_nan_velocity": Expect(3, ("non-finite measured joint velocity on /joint_states",)),
    "command_inf_velocity": Expect(3, ("non-finite commanded joint velocity on /joint_command",)),
    "nan_state_spec": Expect(3, ("non-finite joint position",)),
    # ---- joint names
    "state_duplicate_names": Expect(2, ("{log}", "/joint_states", "duplicate joint names", "panda_joint1")),
    # JointState messages naming different joints are merged (CONTRACT §3): panda_joint7 stops
    # at message 30, the cycles after its last state are unverifiable (no extrapolation)
    "state_missing_joint": Expect(
        3, ("no joint state on /joint_states (panda_joint7) after the cycle stamp",)
    ),
    "state_names_positions_mismatch": Expect(2, ("{log}", "/joint_states", "7 joint names but 5 positions")),
    # ---- stamps
    "state_stamps_backwards": Expect(
        3, ("non-monotonic stamps on /joint_states", "stamp went back by 0.290 s")
    ),
    "state_duplicate_stamp_conflict": Expect(
        3, ("non-monotonic stamps on /joint_states", "repeated with different values")
    ),
    "cloud_stamp_backwards": Expect(
        3, ("cloud stamp not after the previous cloud's", "went back by 0.150 s")
    ),
    "cloud_stamp_duplicate": Expect(3, ("cloud stamp not after the previous cloud's", "same stamp twice")),
    # ---- frames
    "cloud_unknown_frame": Expect(2, ("{log}", "/human/points", "no transform from cloud frame 'camera_9'")),
    "cloud_empty_frame": Expect(2, ("{log}", "/human/points", "empty frame_id")),
    # ---- gaps and missing data
    "camera_dropout": Expect(3, ("camera dropout: no cloud for 1.00 s",)),
    "stale_state": Expect(3, ("stale joint state on /joint_states",)),
    "command_stops": Expect(3, ("joint command on /joint_command too old",)),
    "no_velocity_no_command": Expect(3, ("no measured joint velocity",)),
    "no_cloud_at_start": Expect(3, ("at the start of the recording",)),
    "no_cloud_message": Expect(3, ("no cloud in the recording",)),
    # ---- configurations (all exit 2 before any log is read)
    "cfg_ts_string": Expect(2, CFG + ("safety.stopping_time", "expected a number")),
    "cfg_ts_zero": Expect(2, CFG + ("safety.stopping_time", "must be > 0")),
    "cfg_ts_negative": Expect(2, CFG + ("safety.stopping_time", "must be > 0"), subprocess=True),
    "cfg_ts_nan": Expect(2, CFG + ("safety.stopping_time", "must be finite")),
    "cfg_ts_inf": Expect(2, CFG + ("safety.stopping_time", "must be finite")),
    "cfg_ts_bool": Expect(2, CFG + ("safety.stopping_time", "expected a number")),
    "cfg_ts_missing": Expect(2, CFG + ("safety.stopping_time", "missing required value")),
    "cfg_force_scale_zero": Expect(2, CFG + ("safety.force_scale", "(0, 1]")),
    "cfg_force_scale_two": Expect(2, CFG + ("safety.force_scale", "(0, 1]")),
    "cfg_d_min_negative": Expect(2, CFG + ("safety.d_min", ">= 0")),
    "cfg_state_age_zero": Expect(2, CFG + ("safety.max_state_age", "> 0")),
    "cfg_contact_unknown": Expect(2, CFG + ("safety.contact", "sticky")),
    "cfg_unknown_region": Expect(2, CFG + ("labels.3", "unknown body region 'elbow'")),
    "cfg_label_not_int": Expect(2, CFG + ("labels.three", "not a plain decimal integer")),
    "cfg_label_region_not_string": Expect(2, CFG + ("labels.3", "unknown body region 7")),
    "cfg_missing_labels": Expect(2, CFG + ("[labels]", "at least one label id")),
    "cfg_labels_only_ignore": Expect(2, CFG + ("[labels]", "at least one label id")),
    "cfg_unknown_key": Expect(2, CFG + ("safety.stoping_time", "unknown key")),
    "cfg_unknown_table": Expect(2, CFG + ("topic", "unknown key")),
    "cfg_unknown_base_frame": Expect(2, CFG + ("robot.base_frame", "panda_link99")),
    "cfg_unknown_segment_frame": Expect(2, CFG + ("robot.segments", "no frame 'nowhere'")),
    "cfg_unknown_tool_frame": Expect(2, CFG + ("robot.tool_frame", "tcp_x")),
    "cfg_unknown_builtin": Expect(2, CFG + ("robot.builtin", "r2d2")),
    "cfg_missing_urdf": Expect(2, ("no_such_robot.urdf", "cannot read URDF")),
    "cfg_region_override_bad": Expect(2, CFG + ("body_regions.upper_arm.max_force", "invalid value")),
    "cfg_new_region_incomplete": Expect(2, CFG + ("body_regions.elbow", "a new region needs")),
    "cfg_fixed_joint_unknown": Expect(2, CFG + ("robot.fixed_joints.no_such_joint", "no joint")),
    "cfg_joint_map_wrong_type": Expect(2, CFG + ("robot.joint_map", "expected a table")),
    "cfg_invalid_toml": Expect(2, CFG + ("invalid TOML",)),
    "cfg_topic_missing_in_log": Expect(2, ("{log}", "/people", "topic not found")),
    "cfg_same_topic_twice": Expect(
        2,
        CFG
        + (
            "configuration error",
            "topics.joint_command: topic '/joint_states' is given for two roles, joint_states and joint_command",
        ),
    ),
    "cfg_transform_zero_quat": Expect(2, CFG + ("cloud.transform.rotation_xyzw", "zero norm")),
    "cfg_binary": Expect(2, CFG + ("cannot read configuration",)),
    # ---- violations are reported whatever else is wrong
    "violation_and_dropout": Expect(1, ("camera dropout",), violations=True),
    "violation_truncated": Expect(2, DAMAGED, salvage=True, violations=True),
}

CASES.update(trust_expectations(Expect))  # issue 14: the trust gate (corpus_trust.py)

assert set(CONFIG_EDITS) <= set(CASES), sorted(set(CONFIG_EDITS) - set(CASES))
assert all(e.exit in (1, 2, 3) for e in CASES.values())
