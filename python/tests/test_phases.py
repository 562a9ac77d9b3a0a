"""Phase labels joined from `analyze export`'s Parquet by frame time and particle id."""

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

import vlayer


def test_labels_join_to_the_frames_they_were_computed_on(written):
    phases = vlayer.Phases(written.export, columns=("phase", "x", "y"))
    frames_table = pd.read_parquet(written.ramp_analysis / "frames.parquet")
    run = vlayer.open_run(written.ramp)
    measured = list(run.frames(measuring=True))
    # Tables give times as recorded, to 15 significant digits (docs/tables.md); frames
    # are matched by integer nanoseconds, as vlayer.Phases does.
    ns = lambda t: round(t * 1e9)  # noqa: E731
    assert len(measured) == 9 and [ns(t) for t in phases.times] == [ns(f.time) for f in measured]
    for frame in measured:
        assert frame in phases
        label = phases.of(frame)
        assert set(label) <= {"square", "hexagonal", "liquid"} and len(label) == len(frame.ids)
        # Rows matched by id: the export's positions are the frame's, particle by particle.
        assert np.array_equal(phases.of(frame, "x"), frame.positions[:, 0].astype(np.float64))
        assert np.array_equal(phases.of(frame, "y"), frame.positions[:, 1].astype(np.float64))
        # And the labels are those behind analyze's own frame table.
        row = frames_table[(frames_table["time"] * 1e9).round() == ns(frame.time)]
        assert np.mean(label == "square") == row["square_fraction"].item()
        assert np.mean(label == "liquid") == row["liquid_fraction"].item()


def test_a_frame_the_export_lacks_is_said(written):
    phases = vlayer.Phases(written.export)
    first = next(vlayer.open_run(written.ramp).frames())
    assert not first.measuring and first not in phases
    with pytest.raises(vlayer.PhaseJoinError, match=r"holds no frame at t = 0.0 s \(its 9 frames"):
        phases.of(first)


def test_join_phases_adds_the_columns_to_a_particle_table(written):
    run = vlayer.open_run(written.ramp)
    tables = pd.concat([f.table() for f in run.frames()], ignore_index=True)
    joined = vlayer.join_phases(tables, written.export, columns=("phase", "psi4_abs"))
    assert len(joined) == len(tables) == 19 * 48
    measured = joined["measuring"]
    assert joined.loc[measured, "phase"].notna().all() and joined.loc[~measured, "phase"].isna().all()
    export = pd.read_parquet(written.export)
    assert sorted(joined.loc[measured, "psi4_abs"]) == sorted(export["psi4_abs"])


def test_a_reduced_units_export_is_refused(written, tmp_path):
    table = pq.read_table(written.export)
    metadata = dict(table.schema.metadata or {})
    metadata.update(pq.read_metadata(written.export).metadata)
    metadata[b"unit_system"] = b"reduced"
    reduced = tmp_path / "reduced.parquet"
    pq.write_table(table.replace_schema_metadata(metadata), reduced)
    with pytest.raises(vlayer.PhaseJoinError, match="unit_system is `reduced`"):
        vlayer.Phases(reduced)
    with pytest.raises(vlayer.PhaseJoinError, match="has no column `colour`"):
        vlayer.Phases(written.export, columns=("colour",))
