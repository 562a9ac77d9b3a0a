"""docs/python.md runs as written: its example script on a fresh ramp archive (with the
ramp table of `analyze run`), the excerpt it shows being the script's own text, and
every Python block of the page, in order, and the README's, in a directory whose
`out/` holds the files they name."""

import re
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from conftest import ROOT

DOC = ROOT / "docs" / "python.md"
EXAMPLE = ROOT / "python" / "examples" / "order_by_level.py"
EXCERPT = "# From python/examples/order_by_level.py\n"
README = ROOT / "README.md"


def python_blocks(page=DOC):
    return re.findall(r"```python\n(.*?)```", page.read_text(), flags=re.S)


def run_example(written, tmp_path, archives):
    out = tmp_path / "order.csv"
    done = subprocess.run(
        [sys.executable, str(EXAMPLE), *map(str, archives), "--ramp",
         str(written.ramp_analysis / "ramp.parquet"), "-o", str(out)],
        capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return done.stdout, pd.read_csv(out)


def test_the_example_joins_its_measures_to_the_ramp_table(written, tmp_path):
    printed, table = run_example(written, tmp_path, [written.ramp])
    ramp = pd.read_parquet(written.ramp_analysis / "ramp.parquet")
    assert table["stage"].tolist() == ramp["stage"].tolist() == [0, 1, 2]
    assert table["gamma"].tolist() == ramp["gamma"].tolist()
    # analyze's count of each level's frames is the package's: the same windows.
    assert table["frames_measured"].tolist() == ramp["frames"].tolist() == [3, 3, 3]
    assert table["psi4_global"].between(0, 1).all()
    assert table["layer_alternation"].between(-1, 1).all()
    assert printed.splitlines()[0].split() == list(table.columns)
    # The resumed chain of the same run gives the same table.
    chained = example().order_by_level(written.chain, written.ramp_analysis / "ramp.parquet")
    pd.testing.assert_frame_equal(table, chained, check_dtype=False)


def example():
    """The example script as a module."""
    sys.path.insert(0, str(EXAMPLE.parent))
    try:
        import order_by_level
    finally:
        sys.path.remove(str(EXAMPLE.parent))
    return order_by_level


def test_the_measures_tell_the_square_bilayer_from_the_melt(written):
    import vlayer

    square_order = example().square_order

    frames = list(vlayer.open_run(written.ramp).frames())
    # The ramp starts from a square bilayer (initial.kind = "square_bilayer"): up and
    # down spheres alternate on a square lattice.
    psi4, alternation = square_order(frames[0])
    assert psi4 > 0.95 and alternation > 0.95
    # 48 spheres in 7 sigma melt at once: the windows' frames are disordered.
    later = np.array([square_order(f) for f in frames if f.measuring])
    assert np.all(later[:, 0] < 0.5) and np.all(np.abs(later[:, 1]) < 0.5)


def test_the_excerpt_is_the_script(written):
    excerpts = [b for b in python_blocks() if b.startswith(EXCERPT)]
    assert len(excerpts) == 1
    assert excerpts[0][len(EXCERPT):] in EXAMPLE.read_text()


def test_every_python_block_of_the_page_runs(written, tmp_path, monkeypatch):
    out = tmp_path / "out"
    out.mkdir()
    (out / "ramp.mcap").symlink_to(written.ramp)
    (out / "ramp-analysis").symlink_to(written.ramp_analysis)
    (out / "ramp-particles.parquet").symlink_to(written.export)
    for path in written.chain:
        (out / path.name).symlink_to(path)
    monkeypatch.chdir(tmp_path)
    namespace = {}
    exec("import freud\nimport numpy as np\nimport pandas as pd\n", namespace)
    blocks = python_blocks()
    assert len(blocks) >= 5
    for block in blocks:
        exec(compile(block, str(DOC), "exec"), namespace)
    assert namespace["chain"].paths[-1].name == "run-2.mcap"
    assert set(namespace["particles"]["phase"]) <= {"square", "hexagonal", "liquid"}
    # The README's block: the chain in out/run.mcap, run-1.mcap, run-2.mcap.
    (block,) = [b for b in python_blocks(README) if "import vlayer" in b]
    namespace = {}
    exec(compile(block, str(README), "exec"), namespace)
    assert len(namespace["run"].paths) == 3 and namespace["frame"].measuring
