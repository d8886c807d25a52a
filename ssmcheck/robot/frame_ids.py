"""Frame lookup by name AND type: a URDF joint and a link may share a name (CONTRACT §3).

pinocchio keeps one frame per link (BODY) and one per joint (JOINT / FIXED_JOINT); a name
shared by a joint and a link (legal URDF, e.g. Unitree Z1's `gripperStator`) makes
`getFrameId(name)` raise "Several frames match the filter", and an unknown name returns
`nframes`. Config frames name links first: the link's BODY frame wins, then an operational
frame, then a fixed joint's, then a moving joint's frame.
"""

from __future__ import annotations

import pinocchio as pin

from ..errors import ConfigError

#: Which frame a name means when several share it, in order of preference.
FRAME_PREFERENCE = (
    pin.FrameType.BODY,
    pin.FrameType.OP_FRAME,
    pin.FrameType.FIXED_JOINT,
    pin.FrameType.JOINT,
    pin.FrameType.SENSOR,
)


def find_frame(model: pin.Model, name: str) -> int | None:
    """The frame id for `name` (BODY first, see FRAME_PREFERENCE), or None when there is none."""
    for kind in FRAME_PREFERENCE:
        if model.existFrame(name, kind):
            return int(model.getFrameId(name, kind))
    return None


def frame_id(model: pin.Model, name: str, file: str | None = None, where: str | None = None) -> int:
    """The frame id for `name`; ConfigError naming it when the model has no such frame."""
    fid = find_frame(model, name)
    if fid is None:
        raise ConfigError(f"no frame {name!r} in the model", file=file, where=where)
    return fid
