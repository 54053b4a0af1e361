"""Every shape flies the default case (the Table 3.2 wing at its default mesh and flow)
bitwise reproducibly: the same footprints for any thread count, chunk size or number of
Dask workers, as the plate does (tests/unit/test_montecarlo.py, test_distributed.py)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import icecore as ic
from icecore.montecarlo.runner import run_study

N = 40
SHAPES = {
    "chunk": ic.ChunkSpec(),
    "rod": ic.RodSpec(),
    "disc": ic.DiscSpec(),
}


def _spec(piece, **sampling):
    return ic.StudySpec(plate=piece, n_trajectories=N, seed=1, sampling=ic.SamplingSpec(**sampling))


@pytest.fixture(scope="module")
def studies():
    return {
        name: run_study(_spec(p), threads=2, chunk_size=N, progress=False)
        for name, p in SHAPES.items()
    }


@pytest.mark.parametrize("name", list(SHAPES))
def test_every_shape_is_bitwise_the_same_on_any_threads_and_chunks(studies, name):
    want = studies[name].footprints
    got = run_study(_spec(SHAPES[name]), threads=1, chunk_size=7, progress=False).footprints
    pd.testing.assert_frame_equal(got, want, check_exact=True)
    # every piece is a row; a crossing is on the plane; the sizes are the shape's
    assert list(want["piece"]) == list(range(N))
    crossed = want[want["outcome"] == "crossed"]
    assert len(crossed) > 0
    np.testing.assert_allclose(crossed["x"], 6.5, atol=1e-9)
    dims = SHAPES[name].dims
    assert np.allclose(want[["length", "width", "thickness"]].to_numpy(), dims, rtol=0, atol=0)
    assert np.allclose(want["mass"], SHAPES[name].mass_kg, rtol=0, atol=0)


def test_shapes_fly_differently_from_the_same_release(studies):
    # the same seed gives the same release (positions, attitudes, velocities) to every
    # shape; the footprints differ because the pieces do
    a, b = studies["chunk"].footprints, studies["disc"].footprints
    for c in ("x0", "y0", "z0", "u0", "v0", "w0", "roll0", "pitch0", "yaw0"):
        assert np.array_equal(a[c], b[c])
    assert not np.array_equal(a["z"], b["z"])


def test_drawn_sizes_are_reproducible_per_piece():
    size = ic.SizeSpec(distribution="lognormal", median=1.0, sigma=0.3, low=0.5, high=2.0)
    spec = _spec(ic.ChunkSpec(), size=size)
    a = run_study(spec, threads=2, chunk_size=N, progress=False).footprints
    b = run_study(spec, threads=1, chunk_size=9, progress=False).footprints
    pd.testing.assert_frame_equal(a, b, check_exact=True)
    scale = a["length"].to_numpy() / 0.03
    assert scale.min() >= 0.5 and scale.max() <= 2.0 and np.std(scale) > 0.1
    np.testing.assert_allclose(a["mass"], ic.ChunkSpec().mass_kg * scale**3, rtol=1e-14)


def test_every_shape_is_bitwise_the_same_on_dask_workers(studies):
    distributed = pytest.importorskip("distributed")
    from icecore.montecarlo import distributed as D

    with (
        distributed.LocalCluster(
            n_workers=2,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        for name, piece in SHAPES.items():
            res = D.run_study(_spec(piece), client, chunk_size=N // 4, progress=False)
            assert res.complete
            pd.testing.assert_frame_equal(
                res.footprints, studies[name].footprints, check_exact=True
            )


def test_a_shape_study_saves_and_loads_with_its_piece(studies, tmp_path):
    from icecore.montecarlo.runner import load_study

    res = studies["rod"]
    res.save(tmp_path / "rod")
    back = load_study(tmp_path / "rod")
    assert back.spec == res.spec and isinstance(back.spec.plate, ic.RodSpec)
    pd.testing.assert_frame_equal(back.footprints, res.footprints, check_exact=True)
