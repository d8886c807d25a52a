"""Expected outcomes of the trust-gate cases (corpus_trust.py); merged into manifest.CASES."""

from __future__ import annotations

CFG = ("{config}",)


def trust_expectations(expect: type) -> dict:
    """{case name: Expect} for corpus_trust.trust_cases."""
    E = expect
    bad_key = "is not a plain decimal integer"
    return {
        "cfg_label_leading_zero": E(2, CFG + ("configuration error", "labels.03: label key '03' " + bad_key)),
        "cfg_label_arabic_digit": E(2, CFG + ("labels.\u0663: label key '\u0663' " + bad_key,)),
        "cfg_label_underscore": E(2, CFG + ("labels.3_0: label key '3_0' " + bad_key,)),
        "cfg_label_plus": E(2, CFG + ("labels.+3: label key '+3' " + bad_key,)),
        "cfg_velocity_from_positions_number": E(
            2, CFG + ("safety.velocity_from_positions: expected true or false, got 1",)
        ),
        "cfg_assume_massless_unknown": E(
            2, CFG + ("robot.assume_massless: assume_massless names no link of the model: panda_link42",)
        ),
        "cfg_urdf_dev_zero": E(2, ("configuration error: /dev/zero: URDF is not a regular file",)),
        "cfg_dev_zero": E(
            2, ("configuration error: /dev/zero: configuration is not a regular file",), subprocess=True
        ),
        "cfg_command_on_state_topic": E(
            2,
            CFG
            + (
                "topics.joint_command: topic 'joint_states' is given for two roles, "
                "joint_states and joint_command",
            ),
        ),
        "cfg_urdf_no_inertial": E(
            2,
            CFG
            + (
                "configuration error",
                'robot: the body moved by joint joint_1 (links "link_1") carries no mass',
                "assume_massless",
            ),
        ),
        "state_zero_velocity_1khz": E(
            2,
            (
                "{log}",
                "input error",
                "/joint_states: the measured velocity of joint panda_joint1 disagrees with its positions",
                "the velocity integrates to 0,",
                "velocity_from_positions = true",
            ),
        ),
        # positions in degrees, velocities in rad/s: the velocity check sees it first (2 ms in,
        # before the positions pass the limits); positions and velocities both in degrees are
        # caught by the limit check once the model's limits reach the reader (see the report)
        "state_degrees_1khz": E(
            2,
            ("{log}", "input error", "/joint_states: the measured velocity of joint panda_joint1 disagrees"),
        ),
        "state_held_joint_moves": E(
            2,
            (
                "{log}",
                "input error",
                "/joint_states: joint panda_finger_joint1 is held at 0.02",
                "the log gives 0.05",
                "the cell configuration contradicts the log",
            ),
        ),
        "cloud_fields_overlap": E(
            2,
            (
                "{log}",
                "input error",
                "/human/points: PointFields 'x' (bytes 0..3) and 'y' (bytes 0..3) overlap",
            ),
        ),
        "tf_static_changes": E(
            2,
            (
                "{log}",
                "input error",
                "/tf_static: static transform of 'camera' changes during the recording",
                "first in 'panda_link0' translation [1.2, 0, 1.5] m",
                "later in 'panda_link0' translation [1.2, 0, 1.6] m",
            ),
        ),
        "chunk_zstd_bomb": E(
            2,
            ("{log}", "input damaged", "inflates to more bytes than its declared"),
            salvage=True,
            subprocess=True,
        ),
        "cloud_far_point_beside_violation": E(1, (), violations=True),
    }
