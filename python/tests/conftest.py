"""Archives for the tests: written by `simulate` (and analysed by `analyze`) in the
directory named by VLAYER_TEST_ARCHIVES, which `cargo test -p studies --test
python_package` fills and then runs this suite on; plus the format-v1 fixture of the
repository. Without VLAYER_TEST_ARCHIVES the tests that need those archives skip.

The directory holds (see studies/tests/python_package.rs):
  fixed/run.mcap            a fixed-Gamma run in a circular cell, f64 frames, the
                            tangential spring (contact history), checkpoints
  ramp/run.mcap             the v1 fixture's scene (a 3-level ramp) run by this build
  ramp/analysis/*.parquet   `analyze run` of it (ramp, frames, ...)
  ramp/particles.parquet    `analyze export` of it (the measurement windows' frames)
  chain/run.mcap, run-1.mcap, run-2.mcap
                            the same ramp stopped twice and resumed
  expected.json             what analyze's reader yields for each case
"""

import json
import os
from pathlib import Path

import pytest

import vlayer

ROOT = Path(__file__).resolve().parents[2]
FIXTURE_V1 = ROOT / "data" / "fixtures" / "v1" / "ramp-tiny.mcap"


class Written:
    def __init__(self, root: Path):
        self.root = root
        self.fixed = root / "fixed" / "run.mcap"
        self.ramp = root / "ramp" / "run.mcap"
        self.ramp_analysis = root / "ramp" / "analysis"
        self.export = root / "ramp" / "particles.parquet"
        self.chain = vlayer.chain_files(root / "chain" / "run.mcap")
        self.expected = json.loads((root / "expected.json").read_text())

    def case(self, name):
        """The files of a case: fixed, ramp, chain or v1."""
        return {"fixed": [self.fixed], "ramp": [self.ramp], "chain": self.chain,
                "v1": [FIXTURE_V1]}[name]


@pytest.fixture(scope="session")
def written():
    root = os.environ.get("VLAYER_TEST_ARCHIVES")
    if not root:
        pytest.skip("VLAYER_TEST_ARCHIVES is not set; `cargo test -p studies --test "
                    "python_package` writes the archives and runs these tests")
    return Written(Path(root))
