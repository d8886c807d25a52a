"""Make a log N times longer by repeating a recorded one with shifted stamps (for benchmarks).

    .venv/bin/python benchmarks/stretch_log.py IN.mcap OUT.mcap --repeat 10

Every message is written again per repetition with its log time and, for CDR messages that
start with a std_msgs/Header (JointState, PointCloud2), its header stamp shifted by the
original span (+ one period). /tf_static is written once. Timing and memory of a stretched
log are those of a real log of that length with the same content statistics.
"""

from __future__ import annotations

import argparse
import struct
from pathlib import Path

from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

HEADER_SCHEMAS = {"sensor_msgs/msg/JointState", "sensor_msgs/msg/PointCloud2"}


def shift_stamp(data: bytes, shift_ns: int) -> bytes:
    """Shift the header stamp (sec int32, nanosec uint32) of a little-endian CDR message."""
    if data[:2] != b"\x00\x01":
        raise ValueError("only little-endian CDR is supported")
    sec, nsec = struct.unpack_from("<iI", data, 4)
    total = sec * 1_000_000_000 + nsec + shift_ns
    return data[:4] + struct.pack("<iI", total // 1_000_000_000, total % 1_000_000_000) + data[12:]


def stretch(src: Path, dst: Path, repeat: int) -> None:
    with open(src, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        messages = [(s, c, m) for s, c, m in reader.iter_messages(log_time_order=True)]
    start = messages[0][2].log_time
    span = messages[-1][2].log_time - start
    period = span // max(len(messages) - 1, 1)
    with open(dst, "wb") as out:
        w = Writer(out, compression=CompressionType.ZSTD)
        w.start(profile="ros2", library="ssmcheck-bench-stretch")
        schema_ids, channel_ids = {}, {}
        for s, c, _ in messages:
            if s.id not in schema_ids:
                schema_ids[s.id] = w.register_schema(s.name, s.encoding, s.data)
            if c.id not in channel_ids:
                channel_ids[c.id] = w.register_channel(
                    c.topic, c.message_encoding, schema_ids[s.id], dict(c.metadata)
                )
        for k in range(repeat):
            shift = k * (span + period)
            for s, c, m in messages:
                if c.topic == "/tf_static" and k > 0:
                    continue
                data = shift_stamp(m.data, shift) if s.name in HEADER_SCHEMAS else m.data
                w.add_message(
                    channel_ids[c.id], m.log_time + shift, data, m.publish_time + shift, sequence=m.sequence
                )
        w.finish()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("src", type=Path)
    ap.add_argument("dst", type=Path)
    ap.add_argument("--repeat", type=int, default=10)
    args = ap.parse_args()
    stretch(args.src, args.dst, args.repeat)


if __name__ == "__main__":
    main()
