"""freud on the package's frames against analyze: the Voronoi-weighted bond order that
`analyze` computes for each particle (its default neighbour rule, exported as
psi4_abs and psi6_abs) is freud's, computed on `Frame.freud(unit="sigma")`. A wrong
shift, wrap, box or particle order in `Frame.freud` would not give analyze's values."""

import freud
import numpy as np
import pytest

import vlayer


def voronoi_order(box, points, k):
    voronoi = freud.locality.Voronoi()
    voronoi.compute((box, points))
    order = freud.order.Hexatic(k=k, weighted=True)
    order.compute((box, points), neighbors=voronoi.nlist)
    return np.abs(order.particle_order)


def test_freud_gives_analyzes_bond_order(written):
    run = vlayer.open_run(written.ramp)
    phases = vlayer.Phases(written.export, columns=("psi4_abs", "psi6_abs"))
    measured = list(run.frames(measuring=True))
    assert len(measured) == 9
    for frame in measured:
        box, points = frame.freud(unit="sigma")
        for k in (4, 6):
            ours = voronoi_order(box, points, k)
            theirs = phases.of(frame, f"psi{k}_abs")
            # float32 points against analyze's float64: a few 1e-6 at most.
            assert np.max(np.abs(ours - theirs)) < 2e-5, (frame.time, k)
            assert np.std(theirs) > 0.05     # values that differ from particle to particle


def test_sigma_units_scale_the_metre_system(written):
    for path in (written.ramp, written.fixed):
        run = vlayer.open_run(path)
        frame = next(run.frames())
        sigma = run.geometry.diameter
        box_m, points_m = frame.freud()
        box_s, points_s = frame.freud(unit="sigma")
        assert (box_s.Lx, box_s.Ly) == pytest.approx((box_m.Lx / sigma, box_m.Ly / sigma))
        assert box_s.is2D and np.all(points_s[:, 2] == 0)
        # The same points, to float32 rounding (a point on the box edge may wrap to the
        # other edge: compared by minimum image).
        apart = box_m.wrap(points_s.astype(np.float64) * sigma - points_m)
        assert np.max(np.abs(apart)) < 1e-5 * sigma
    with pytest.raises(ValueError, match="length unit 'mm' is not one of the allowed: 'm', 'sigma'"):
        frame.freud(unit="mm")
