"""--jobs N gives byte-identical outputs to --jobs 1 (CONTRACT §5, issue 8)."""

from __future__ import annotations

from click.testing import CliRunner

from ssmcheck.cli import main
from ssmcheck.config import load_config
from ssmcheck.robot import RobotModel

from .calibrated import reference_utilisation, write_calibrated_log, write_cell


def test_jobs_2_is_byte_identical_to_jobs_1(tmp_path):
    cell = write_cell(tmp_path)
    cfg = load_config(cell)
    u0 = reference_utilisation(cfg, RobotModel.from_config(cfg))
    log = tmp_path / "long.mcap"
    write_calibrated_log(log, [0.3, 0.9, 1.2, 0.5, 1.05, 0.7] * 100, u0)  # 600 cycles, 3 batches
    outputs = {}
    for jobs in (1, 2):
        j, c = tmp_path / f"v{jobs}.json", tmp_path / f"c{jobs}.csv"
        res = CliRunner().invoke(main, ["verify", str(log), "--config", str(cell), "--jobs", str(jobs),
                                        "--json", str(j), "--cycles", str(c), "--quiet"])
        assert res.exit_code == 1, res.output
        outputs[jobs] = (j.read_bytes(), c.read_bytes())
    assert outputs[1][1] == outputs[2][1]
    # the verdict records the command line, which differs only in the --jobs value and paths
    import json

    v1, v2 = json.loads(outputs[1][0]), json.loads(outputs[2][0])
    assert v1.pop("command") != v2.pop("command")
    assert v1 == v2
    assert outputs[1][0].count(b"\n") == outputs[2][0].count(b"\n")
