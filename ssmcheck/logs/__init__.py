"""Log reading: MCAP files and ROS 2 bags -> verified cycles (CONTRACT §3), and inspection.

`evidence.write_evidence` cuts a CRC-validated excerpt of a log around a violation (the
report's evidence MCAPs).
"""

from .recording import Recording, open_recording
from .types import Cycle, FileInfo, Interval, RecordingInfo

__all__ = ["Cycle", "FileInfo", "Interval", "Recording", "RecordingInfo", "open_recording"]
