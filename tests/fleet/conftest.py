"""A simulated fleet (written once per session) and an in-process Dask cluster.

10 distinct simulator runs (2 scenarios, 3 policies, 4 faults, several seeds), each copied
into 5 cell folders with their cell.toml (cell_4 stricter: force_scale 0.5): 50 recordings,
plus `solo.mcap` with its `solo.toml` beside it, `bags/shift_bag/` (a ROS 2 bag directory:
metadata.yaml + one MCAP file; bags/cell.toml) and `orphan.mcap` without any cell.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from ssmcheck.simulate.run import SimSpec, simulate

SPECS = [
    SimSpec(scenario="handover", policy="mixed", seed=1),
    SimSpec(scenario="handover", policy="ssm", seed=2),
    SimSpec(scenario="handover", policy="pfl", seed=3),
    SimSpec(scenario="intrusion", policy="mixed", seed=4),
    SimSpec(scenario="intrusion", policy="ssm", seed=5),
    SimSpec(scenario="handover", policy="mixed", seed=6, fault="sign"),
    SimSpec(scenario="handover", policy="mixed", seed=7, fault="ignore-region"),
    SimSpec(scenario="intrusion", policy="mixed", seed=8, fault="late"),
    SimSpec(scenario="handover", policy="pfl", seed=9, fault="drop"),
    SimSpec(scenario="intrusion", policy="pfl", seed=10, fault="sign"),
]
N_CELLS = 5
DURATION = 1.2  # [s] of simulated log per recording
FLEET_SIZE = len(SPECS) * N_CELLS + 3
BAG_METADATA = """rosbag2_bagfile_information:
  version: 5
  storage_identifier: mcap
  relative_file_paths:
    - shift_bag_0.mcap
"""


def _short(spec: SimSpec) -> SimSpec:
    return SimSpec(**{**spec.__dict__, "duration": DURATION, "decimation": 8})


@pytest.fixture(scope="session")
def sims(tmp_path_factory: pytest.TempPathFactory) -> list[Path]:
    """The distinct simulated logs (with their OUT.toml beside them)."""
    folder = tmp_path_factory.mktemp("sims")
    out = []
    for k, spec in enumerate(SPECS):
        path = folder / f"run_{k:02d}.mcap"
        simulate(_short(spec), path)
        out.append(path)
    return out


@pytest.fixture(scope="session")
def fleet_dir(sims: list[Path], tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The fleet directory: cell_0 ... cell_4 (cell.toml each), solo.mcap + solo.toml, orphan.mcap."""
    root = tmp_path_factory.mktemp("fleet")
    cell_text = sims[0].with_suffix(".toml").read_text(encoding="utf-8")
    for c in range(N_CELLS):
        folder = root / f"cell_{c}"
        folder.mkdir()
        text = cell_text.replace("force_scale = 1.0", "force_scale = 0.5") if c == N_CELLS - 1 else cell_text
        (folder / "cell.toml").write_text(text, encoding="utf-8")
        for sim in sims:
            shutil.copyfile(sim, folder / sim.name)
    shutil.copyfile(sims[1], root / "solo.mcap")
    shutil.copyfile(sims[1].with_suffix(".toml"), root / "solo.toml")
    shutil.copyfile(sims[2], root / "orphan.mcap")
    bag = root / "bags" / "shift_bag"
    bag.mkdir(parents=True)
    (bag / "metadata.yaml").write_text(BAG_METADATA, encoding="utf-8")
    shutil.copyfile(sims[5], bag / "shift_bag_0.mcap")
    shutil.copyfile(sims[5].with_suffix(".toml"), root / "bags" / "cell.toml")
    return root


@pytest.fixture(scope="session")
def small_fleet(sims: list[Path], tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Four recordings in two cells (one a violation fault), for the multi-process tests."""
    root = tmp_path_factory.mktemp("small")
    for c, picks in enumerate([(0, 5), (3, 6)]):
        folder = root / f"cell_{c}"
        folder.mkdir()
        shutil.copyfile(sims[0].with_suffix(".toml"), folder / "cell.toml")
        for k in picks:
            shutil.copyfile(sims[k], folder / sims[k].name)
    return root


@pytest.fixture(scope="session")
def thread_client():
    """An in-process LocalCluster: 2 workers (threads of this process), 1 thread each."""
    from distributed import Client, LocalCluster

    with (
        LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None) as cluster,
        Client(cluster) as client,
    ):
        yield client
