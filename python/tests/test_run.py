"""Runs read through the package: a fixed run, a ramp, a resumed chain of three files and
the format-v1 fixture, against what analyze's own reader yields for each (expected.json,
written by the Rust side), and the tables against the runs' protocols."""

import math
import shutil
import warnings

import numpy as np
import pandas as pd
import pytest
from mcap.reader import make_reader

import vlayer
from conftest import FIXTURE_V1

CASES = ["fixed", "ramp", "chain", "v1"]


def frames_of(paths, **options):
    with warnings.catch_warnings():
        warnings.simplefilter("error")      # none of these runs warrants a warning
        run = vlayer.open_run(paths)
        return run, list(run.frames(**options))


@pytest.mark.parametrize("case", CASES)
def test_frames_are_what_analyze_reads(written, case):
    expected = written.expected[case]
    run, frames = frames_of(written.case(case))
    stamps = [dict(time=f.time, step=f.step, stage=f.stage, measuring=f.measuring, file=f.file)
              for f in frames]
    assert stamps == expected["frames"]
    assert run.repeated_frames == expected["repeated_frames"]
    for frame, want in ((frames[0], expected["first"]), (frames[-1], expected["last"])):
        assert frame.time == want["time"]
        assert frame.ids.tolist() == want["ids"]
        # analyze widens f32 frames to f64, exactly.
        assert np.array_equal(frame.positions.astype(np.float64).ravel(), want["position"])
        assert np.array_equal(frame.velocities.astype(np.float64).ravel(), want["velocity"])
        assert frame.positions.shape == frame.velocities.shape == (len(frame.ids), 3)
    measured = [f for f in run.frames(measuring=True)]
    assert [f.time for f in measured] == [s["time"] for s in expected["frames"] if s["measuring"]]


@pytest.mark.parametrize("case", CASES)
def test_events_are_the_files_events(written, case):
    run = vlayer.open_run(written.case(case))
    events = run.events()
    per_file = written.expected[case]["events"]
    # Each file's events, the part its continuation wrote again left out.
    want = []
    for k, file_events in enumerate(per_file):
        resumed = per_file[k + 1][0]["step"] if k + 1 < len(per_file) else math.inf
        want += [dict(e, file=k) for e in file_events if e["step"] <= resumed]
    got = events.drop(columns=["event"]).to_dict("records")
    assert got == [{c: e[c] for c in events.columns if c != "event"} for e in want]
    assert list(events["event"]) == [vlayer.EVENT_KINDS[k] for k in events["kind"]]


def test_a_resumed_chain_is_the_uninterrupted_run(written):
    assert [p.name for p in written.chain] == ["run.mcap", "run-1.mcap", "run-2.mcap"]
    whole, whole_frames = frames_of([written.ramp])
    chain, chain_frames = frames_of(written.chain)
    assert sorted({f.file for f in chain_frames}) == [0, 1, 2]
    assert len(chain_frames) == len(whole_frames) == 19
    for a, b in zip(whole_frames, chain_frames):
        assert (a.time, a.step, a.stage, a.measuring, a.gamma, a.drive_phase, a.plate_z) == \
               (b.time, b.step, b.stage, b.measuring, b.gamma, b.drive_phase, b.plate_z)
        for x, y in ((a.ids, b.ids), (a.positions, b.positions), (a.velocities, b.velocities),
                     (a.spins, b.spins)):
            assert np.array_equal(x, y)
    clock = ["file", "wall_seconds", "particle_steps_per_second"]
    pd.testing.assert_frame_equal(whole.diagnostics().drop(columns=clock),
                                  chain.diagnostics().drop(columns=clock))
    pd.testing.assert_frame_equal(whole.plate().drop(columns="file"),
                                  chain.plate().drop(columns="file"))
    pd.testing.assert_frame_equal(whole.levels(), chain.levels())
    pd.testing.assert_frame_equal(whole.windows(), chain.windows())
    assert chain.state == whole.state == "finished"
    # The chain's own events: each stop and its resumption.
    events = chain.events()
    assert list(events.loc[events["event"].isin(["run_interrupted", "resumed"]), "event"]) == \
        ["run_interrupted", "resumed", "run_interrupted", "resumed"]


def test_the_fixed_run(written):
    run, frames = frames_of([written.fixed])
    g = run.geometry
    assert (g.source, g.boundary, g.protocol, g.count, g.levels) == ("/geometry", "circular", "fixed", 120, (2.0,))
    assert g.stage_durations == (0.3,) and g.frame_every_periods == 1
    assert g.packing_fraction == pytest.approx(0.8)
    assert len(frames) == 19 and all(f.positions.dtype == np.float64 for f in frames)
    assert all(f.spins is not None and f.spins.shape == (120, 3) for f in frames)
    levels = run.levels()
    assert levels[["stage", "gamma", "time_start", "time_end"]].values.tolist()[0] == pytest.approx([0, 2.0, 0.0, 0.3])
    assert len(levels) == 1 and levels["steady"][0]
    windows = run.windows()
    assert len(windows) == 1 and windows["time_end"][0] == pytest.approx(0.3)
    assert 0.1 <= windows["time_start"][0] < 0.3
    diagnostics = run.diagnostics()
    assert len(diagnostics) == 18 and (diagnostics["time"].diff().dropna() > 0).all()
    assert (diagnostics["gamma"] == 2.0).all() and (diagnostics["kinetic_xy"] > 0).all()
    plate = run.plate()
    assert len(plate) == 361
    # The plate moves as A sin(omega t) with Gamma = A omega^2 / g.
    omega = 2 * math.pi * g.frequency
    amplitude = 2.0 * g.gravity / omega ** 2
    assert np.allclose(plate["position"], amplitude * np.sin(omega * plate["time"]), atol=1e-12 + 1e-9 * amplitude)
    assert run.checkpoints()["time"].tolist() == pytest.approx([0.1, 0.2, 0.3])
    radius = g.boundary_size[0] / 2
    for frame in frames:
        assert np.all(np.hypot(frame.positions[:, 0], frame.positions[:, 1]) < radius)
        h = frame.heights
        assert np.all(h > 0.4 * g.diameter) and np.all(h < g.gap - 0.4 * g.diameter)
        box, points = frame.freud()
        assert box.is2D and box.Lx == pytest.approx(2 * g.boundary_size[0])
        assert points.dtype == np.float32 and np.all(points[:, 2] == 0)
        assert np.array_equal(points[:, :2], frame.positions[:, :2].astype(np.float32))


def test_the_ramp(written):
    run, frames = frames_of([written.ramp])
    g = run.geometry
    assert (g.boundary, g.protocol, g.levels, g.stage_durations) == ("periodic", "ramp", (1.8, 1.85, 1.9), ())
    levels = run.levels()
    assert levels["gamma"].tolist() == [1.8, 1.85, 1.9]
    assert levels["time_start"].tolist() == pytest.approx([0.0, 0.1, 0.2])
    assert levels["time_end"].tolist() == pytest.approx([0.1, 0.2, 0.3])
    assert levels["steady"].tolist() == [False, False, False]   # settle_max is too short
    windows = run.windows()
    assert windows["stage"].tolist() == [0, 1, 2]
    assert (windows["time_end"] - windows["time_start"]).tolist() == pytest.approx([0.05] * 3)
    lx, ly = g.boundary_size
    for frame in frames:
        assert frame.gamma == levels["gamma"][frame.stage]
        assert frame.spins is not None and frame.positions.dtype == np.float32
        box, points = frame.freud()
        assert (box.Lx, box.Ly) == pytest.approx((lx, ly)) and box.is2D
        assert np.all(np.abs(points[:, :2]) <= np.float32(lx / 2)) and np.all(points[:, 2] == 0)
        # Shifted by half the box and wrapped: the minimum-image distance is unchanged.
        d = frame.positions[1, :2] - frame.positions[0, :2]
        d -= np.array([lx, ly], dtype=d.dtype) * np.round(d / np.array([lx, ly], dtype=d.dtype))
        assert np.allclose(box.compute_distances(points[[0]], points[[1]])[0], np.hypot(*d), rtol=1e-5)
        table = frame.table()
        assert table["id"].tolist() == frame.ids.tolist()
        assert list(table.columns[:3]) == ["time", "step", "id"] and "wz" in table.columns


def test_the_v1_fixture_takes_its_geometry_from_the_scene(written):
    run, frames = frames_of([FIXTURE_V1])
    g = run.geometry
    assert g.source == "scene_json" and g.protocol == "ramp" and g.levels is None
    assert (g.diameter, g.count, g.boundary, g.frequency, g.gravity) == (0.0015875, 48, "periodic", 60.0, 9.81)
    assert g.boundary_size == (0.011101718363669128, 0.011101718363669128)
    # The same scene run by this build: its /geometry record says the same.
    assert g.same_run(vlayer.open_run(written.ramp).geometry)
    assert run.levels()["gamma"].tolist() == pytest.approx([1.8, 1.85, 1.9])
    assert len(frames) == 19 and len(run.diagnostics()) == 18


def test_files_that_are_not_one_run_are_refused(written, tmp_path):
    chain = written.chain
    with pytest.raises(vlayer.NotOneRun, match=r"run-2.mcap does not continue .*run.mcap: it resumes from a checkpoint at step \d+, and the file before it has none there"):
        vlayer.open_run([chain[0], chain[2]])
    with pytest.raises(vlayer.NotOneRun, match="starts a run of its own"):
        vlayer.open_run([chain[0], written.ramp])
    with pytest.raises(vlayer.NotOneRun, match="geometry"):
        vlayer.open_run([written.ramp, written.fixed])
    with pytest.raises(vlayer.NotOneRun, match="give a run's files in the order they were written"):
        vlayer.open_run([chain[1], chain[0]])


def test_a_truncated_file_is_read_up_to_its_last_complete_chunk(written, tmp_path):
    cut = tmp_path / "cut.mcap"
    data = written.fixed.read_bytes()
    cut.write_bytes(data[:len(data) // 2])
    with pytest.warns(vlayer.ArchiveWarning) as caught:
        run = vlayer.open_run(cut)
    said = [str(w.message) for w in caught]
    assert any("cut.mcap is truncated: it ends in an unfinished record" in m for m in said), said
    assert any("cut.mcap is incomplete: its last level is incomplete" in m for m in said), said
    assert run.state == "incomplete"
    with warnings.catch_warnings():
        warnings.simplefilter("error")      # said once, at open
        frames = list(run.frames())
    whole = list(vlayer.open_run(written.fixed).frames())
    assert 0 < len(frames) < len(whole)
    assert all(np.array_equal(a.positions, b.positions) for a, b in zip(frames, whole))


def test_bad_files_get_errors_that_name_them(written, tmp_path):
    text = tmp_path / "scene.toml"
    shutil.copy(written.root / "fixed" / "scene.toml", text)
    with pytest.raises(vlayer.ArchiveError, match=r"scene.toml is not a vlayer archive: it does not start with the MCAP magic"):
        vlayer.open_run(text)
    with pytest.raises(vlayer.ArchiveError, match="cannot open archive .*missing.mcap"):
        vlayer.open_run(tmp_path / "missing.mcap")
    damaged = tmp_path / "damaged.mcap"
    data = bytearray(written.fixed.read_bytes())
    with open(written.fixed, "rb") as stream:
        chunk = make_reader(stream).get_summary().chunk_indexes[1]
    data[chunk.chunk_start_offset + chunk.chunk_length - 10] ^= 0xFF   # in its compressed records
    damaged.write_bytes(bytes(data))
    with pytest.raises(vlayer.ArchiveError, match="damaged.mcap is corrupt"):
        run = vlayer.open_run(damaged)
        list(run.frames())
