"""Log reading: MCAP files and ROS 2 bags -> verified cycles (CONTRACT §3), and inspection.

Owns: files and damage (source; a LOG argument's files: log_paths; chunk records: chunks),
message decoding (decode, fastcdr, pointcloud; joint states and commands of a chunk in bulk:
bulkcdr, joint_blocks),
normalisation into the model's joints and the base frame (normalise, frames), cycle assembly
(assembler; its state digests: digest), one pass (reading), open_recording / Recording (recording), log-time windows
(windowing), and the `inspect` report (inspect).
May import: ssmcheck.config, ssmcheck.errors, ssmcheck.status (never audit, report, cli).
`evidence.write_evidence` cuts a CRC-validated excerpt of a log around a violation (the
report's evidence MCAPs).
"""

from .recording import Recording, open_recording
from .types import Cycle, FileInfo, Interval, RecordingInfo

__all__ = ["Cycle", "FileInfo", "Interval", "Recording", "RecordingInfo", "open_recording"]
