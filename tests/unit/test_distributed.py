"""Dask runner: bitwise equal to the in-process runner, warm workers, resume across runners,
sweeps that share N, the ``icecore sweep`` command, clean errors.

One 2-worker LocalCluster on the loopback interface serves the module (about 3 s to start).
"""

import os
import subprocess
import sys
import threading

import pandas as pd
import pytest

distributed = pytest.importorskip("distributed")

from icecore.montecarlo import distributed as D  # noqa: E402
from icecore.montecarlo import runner  # noqa: E402
from icecore.montecarlo import sweep as S  # noqa: E402
from icecore.montecarlo.runner import load_study  # noqa: E402
from icecore.specs import (  # noqa: E402
    AircraftSpec,
    PlateSpec,
    SpecError,
    StudySpec,
    WingSpec,
    save_toml,
)
from icecore.store import StoreError, write_parquet  # noqa: E402

# The exact velocity model: no 34 MB fast-field table to build (~5 s) for each new flow.
SPEC = StudySpec(
    wing=WingSpec.thesis_mesh(), n_trajectories=120, dt=1e-3, seed=11, velocity_model="exact"
)
CHUNK = 25  # 5 tasks, the last one short


@pytest.fixture(scope="module")
def client():
    from distributed import Client, LocalCluster

    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    ) as cluster:
        with Client(cluster) as c:
            yield c


@pytest.fixture(scope="module")
def ref():
    return runner.run_study(SPEC)


def assert_same(a: pd.DataFrame, b: pd.DataFrame) -> None:
    pd.testing.assert_frame_equal(a, b, check_exact=True)


@pytest.mark.parametrize("flow_on", ["client", "cluster", "workers"])
def test_bitwise_equal_to_in_process_runner(client, ref, flow_on):
    calls = []
    res = D.run_study(
        SPEC, client, chunk_size=CHUNK, flow_on=flow_on, progress=lambda d, n: calls.append((d, n))
    )
    assert res.complete
    assert_same(res.footprints, ref.footprints)
    assert list(res.footprints["piece"]) == list(range(SPEC.n_trajectories))
    assert calls[0] == (0, 120) and calls[-1] == (120, 120)
    assert [d for d, _ in calls] == sorted(d for d, _ in calls) and len(calls) == 6


# The default study: the fast field, and a flow combined from the cached flow basis (whose
# tables its fast field is combined from).  SPEC above flies the exact field and missed that
# a flow shipped to the workers lost its basis and tabulated its own (issue "Risk along the
# whole leading edge", item 5: crossings off by up to 5e-5 m).
DEFAULT_SPECS = {
    "wing": StudySpec(n_trajectories=128, seed=1),
    "aircraft": StudySpec(aircraft=AircraftSpec.small_wing_body(), n_trajectories=48, seed=1),
}


@pytest.mark.parametrize("body", list(DEFAULT_SPECS))
def test_default_study_bitwise_equal_to_in_process_runner(client, body):
    spec = DEFAULT_SPECS[body]
    want = runner.run_study(spec, progress=False)
    assert want.flow.solver_info.get("from_basis")
    res = D.run_study(spec, client, chunk_size=spec.n_trajectories // 2, progress=False)
    assert res.complete
    assert_same(res.footprints, want.footprints)


def test_kernels_compiled_once_per_worker_not_per_task(client):
    def signatures():
        from icecore.flow.kernels import influence, tables, velocity
        from icecore.particle.kernels import aero, events, integrator

        return sum(
            len(getattr(m, k).signatures)
            for m in (influence, velocity, tables, aero, events, integrator)
            for k in dir(m)
            if hasattr(getattr(m, k), "signatures")
        )

    warm = D.warm_workers(client)
    assert len(warm) == 2 and all(t > 0 for t in warm.values())
    before = client.run(signatures)
    assert all(v > 0 for v in before.values())
    D.run_study(SPEC.replace(seed=12), client, chunk_size=CHUNK)
    assert client.run(signatures) == before  # nothing compiled inside a task


def test_resume_across_runners(client, ref, tmp_path):
    # in-process runner killed (cancelled) after 2 chunks, finished on the cluster
    d = tmp_path / "a"
    ev = threading.Event()
    part = runner.run_study(
        SPEC,
        chunk_size=CHUNK,
        results_dir=d,
        cancel=ev,
        progress=lambda done, n: ev.set() if done >= 2 * CHUNK else None,
    )
    assert not part.complete and len(list((d / "chunks").glob("chunk-*.parquet"))) == 2
    seen = []
    res = D.run_study(
        SPEC, client, results_dir=d, resume=True, progress=lambda done, n: seen.append(done)
    )
    assert seen[0] == 2 * CHUNK  # the saved chunks were read back, not re-run
    assert_same(res.footprints, ref.footprints)
    assert_same(load_study(d).footprints, ref.footprints)
    # and the other way: the cluster run is cancelled, the in-process runner finishes it
    d2 = tmp_path / "b"
    ev2 = threading.Event()
    part = D.run_study(
        SPEC,
        client,
        chunk_size=CHUNK,
        results_dir=d2,
        cancel=ev2,
        progress=lambda done, n: ev2.set() if done > 0 else None,
    )
    assert not part.complete and len(part.footprints) % CHUNK == 0 and len(part.footprints) < 120
    assert_same(part.footprints, ref.footprints.iloc[: len(part.footprints)])
    assert_same(runner.run_study(SPEC, results_dir=d2, resume=True).footprints, ref.footprints)
    with pytest.raises(SpecError, match="resume"):
        D.run_study(SPEC, client, results_dir=d2)


def test_sweep_shares_n_and_matches_single_studies(client, tmp_path):
    base = StudySpec(
        wing=WingSpec.thesis_mesh(), n_trajectories=10, dt=1e-3, seed=3, velocity_model="exact"
    )
    out = tmp_path / "sweep"
    res = S.run_sweep(
        base, aoa_deg=[0, 5], sweep_deg=[20], n=[40, 15], client=client, chunk_size=16, out_dir=out
    )
    assert list(res) == [(0.0, 20.0, 15), (0.0, 20.0, 40), (5.0, 20.0, 15), (5.0, 20.0, 40)]
    for (a, s, n), r in res.items():
        assert (
            r.spec.n_trajectories == n and r.spec.flow.aoa_deg == a and r.spec.wing.sweep_deg == s
        )
        assert_same(load_study(out / S.case_name(a, s, n)).footprints, r.footprints)
    single = base.replace(
        n_trajectories=15,
        flow={**base.flow.model_dump(), "aoa_deg": 5.0},
        wing={**base.wing.model_dump(), "sweep_deg": 20.0},
    )
    assert_same(
        res[(5.0, 20.0, 15)].footprints, runner.run_study(single).footprints
    )  # the first 15 of 40 = a study of 15
    assert_same(res[(5.0, 20.0, 40)].footprints.iloc[:15], res[(5.0, 20.0, 15)].footprints)
    summary = pd.read_csv(out / "summary.csv")
    assert len(summary) == 4 and set(summary.columns) >= {
        "aoa_deg",
        "sweep_deg",
        "n",
        "crossed",
        "struck",
        "mean_y",
        "std_y",
        "mean_z",
        "std_z",
    }
    row = summary[(summary.aoa_deg == 5) & (summary.n == 40)].iloc[0]
    crossed = res[(5.0, 20.0, 40)].crossed
    assert row.crossed == len(crossed) and row.mean_y == pytest.approx(
        crossed["y"].mean(), rel=1e-12
    )
    with pytest.raises(SpecError, match="aoa_deg"):  # every case validated before anything runs
        S.run_sweep(base, aoa_deg=[0, 45], client=client)


def test_cli_sweep_on_a_running_scheduler(client, tmp_path):
    out = tmp_path / "cli"
    addr = client.scheduler.address
    toml = tmp_path / "base.toml"
    save_toml(SPEC, toml)
    cmd = [
        sys.executable,
        "-m",
        "icecore.ui.cli",
        "sweep",
        str(toml),
        "--aoa",
        "2",
        "--n",
        "30",
        "--seed",
        "4",
        "--scheduler",
        addr,
        "--chunk-size",
        "16",
        "--out",
        str(out),
    ]
    p = subprocess.run(
        cmd,
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "PYTHONWARNINGS": "ignore"},
    )
    assert p.returncode == 0, p.stderr[-2000:]
    want = runner.run_study(
        SPEC.replace(n_trajectories=30, seed=4, flow={**SPEC.flow.model_dump(), "aoa_deg": 2.0})
    )
    assert_same(load_study(out / "aoa2_sweep0_n30").footprints, want.footprints)
    assert (out / "summary.csv").is_file() and "crossed" in p.stdout


def test_worker_errors_reach_the_client_as_spec_errors(client):
    thick = SPEC.replace(plate=PlateSpec(length=0.2, width=0.1, thickness=0.05), n_trajectories=10)
    with pytest.raises(SpecError, match="thickness"):
        D.run_study(thick, client)
    assert (
        len(D.run_study(SPEC.replace(n_trajectories=5), client).footprints) == 5
    )  # the cluster is still fine


def test_bad_arguments_and_unreachable_scheduler(client):
    for kwargs, words in [
        ({"chunk_size": 0}, "chunk_size"),
        ({"flow_on": "gpu"}, "flow_on"),
        ({"cancel": 3}, "cancel"),
    ]:
        with pytest.raises(SpecError, match=words):
            D.run_study(SPEC, client, **kwargs)
    with pytest.raises(SpecError, match="StudySpec"):
        D.run_study({"n_trajectories": 3}, client)
    with pytest.raises(OSError, match="cannot reach the Dask scheduler"):
        D.connect("tcp://127.0.0.1:1", timeout=1)
    with pytest.raises(SpecError, match="scheduler"):
        D.connect("bogus://nowhere")


def test_damaged_chunks_are_reported_by_file(client, tmp_path):
    d = tmp_path / "run"
    ev = threading.Event()
    runner.run_study(
        SPEC,
        chunk_size=CHUNK,
        results_dir=d,
        cancel=ev,
        progress=lambda done, n: ev.set() if done >= 2 * CHUNK else None,
    )
    first, second = sorted((d / "chunks").glob("chunk-*.parquet"))
    second.write_bytes(first.read_bytes())  # a chunk holding the wrong pieces
    with pytest.raises(
        StoreError, match="chunk-0000000025.parquet.*not pieces 25 .. 49.*delete it"
    ):
        D.run_study(SPEC, client, results_dir=d, resume=True)
    second.write_bytes(b"PAR1 not really parquet PAR1")
    with pytest.raises(
        StoreError, match="chunk-0000000025.parquet.*not a readable Parquet table.*delete it"
    ):
        D.run_study(SPEC, client, results_dir=d, resume=True)
    (d / "run.json").write_text("{ not json")
    with pytest.raises(
        ValueError, match="run.json"
    ):  # SpecError or the store's StoreError, naming the file
        D.run_study(SPEC, client, results_dir=d, resume=True)


@pytest.mark.parametrize("damage", ["nan", "inf"])
def test_non_finite_chunk_refused_alike_by_both_runners(client, tmp_path, damage):
    """One check of a chunk read back on resume (runner.read_chunk): a chunk holding a
    non-finite number is refused in process and on Dask, with the very same error."""
    spec = StudySpec(
        wing=WingSpec(n_chord=18, n_span=5, chord_spacing="cosine"),
        n_trajectories=12,
        dt=1e-3,
        seed=3,
        velocity_model="exact",
    )
    d = tmp_path / "run"
    ev = threading.Event()
    runner.run_study(
        spec,
        chunk_size=4,
        threads=1,
        results_dir=d,
        cancel=ev,
        progress=lambda done, n: ev.set() if done >= 8 else None,
    )
    second = sorted((d / "chunks").glob("chunk-*.parquet"))[1]
    frame = runner.read_chunk(second, 4, 8)  # readable and valid before the damage
    frame.loc[2, "z"] = float(damage)
    write_parquet(frame, second)  # a well-formed Parquet file: only the value is wrong
    errors = []
    for run in (
        lambda: runner.run_study(spec, results_dir=d, resume=True),
        lambda: D.run_study(spec, client, results_dir=d, resume=True),
    ):
        with pytest.raises(
            StoreError, match=r"chunk-0000000004.parquet: column 'z' must hold finite numbers"
        ) as err:
            run()
        errors.append(err.value)
    assert type(errors[0]) is type(errors[1]) and str(errors[0]) == str(errors[1])
    assert not (d / "footprints.parquet").exists() and not (d / "meta.json").exists()


def test_default_local_cluster(ref):
    """client=None starts (and closes) a private LocalCluster on 127.0.0.1."""
    res = D.run_study(SPEC.replace(n_trajectories=30), n_workers=1)
    assert res.timings["workers"] == 1
    assert_same(
        res.footprints, ref.footprints.iloc[:30]
    )  # the first 30 pieces of a study are a study of 30


def test_an_envelope_is_each_cases_own_study_on_dask_and_in_process(client, tmp_path):
    """Every case of an envelope (AOA x speed x shed line x piece size) is bitwise the
    study of its own spec, on the cluster and in process; the summary's interval is the
    Wilson interval of its counts."""
    from statsmodels.stats.proportion import proportion_confint

    base = StudySpec(
        wing=WingSpec.thesis_mesh(), n_trajectories=12, dt=1e-3, seed=3, velocity_model="exact"
    )
    grid = dict(aoa_deg=[0, 5], speed=[113.0], lines=[(2.0, 3.0), (3.0, 4.5)], size=[1.0, 1.5])
    res, summary = S.run_envelope(base, **grid, client=client, chunk_size=8, out_dir=tmp_path)
    here, summary2 = S.run_envelope(base, **grid, in_process=True)
    assert len(res) == 8 and list(res) == list(here)
    pd.testing.assert_frame_equal(summary.drop(columns="folder"), summary2.drop(columns="folder"))
    for key, r in res.items():
        a, u, y0, y1, k = key
        spec = r.spec
        assert spec.flow.aoa_deg == a and spec.flow.speed == u
        assert (spec.shed.line.start, spec.shed.line.end) == (y0, y1)
        assert spec.plate.length == pytest.approx(base.plate.length * k)
        assert spec.plate.mass_kg == pytest.approx(base.plate.mass_kg * k**3)
        alone = runner.run_study(spec)
        assert_same(r.footprints, alone.footprints)
        assert_same(here[key].footprints, alone.footprints)
    row = summary.iloc[0]
    lo, hi = proportion_confint(int(row.ingested), int(row.n), alpha=0.05, method="wilson")
    assert (row.p_low, row.p_high) == (pytest.approx(lo), pytest.approx(hi))
    assert (tmp_path / "envelope.csv").exists()
    with pytest.raises(SpecError, match="size = 50: must be within"):
        S.envelope_specs(base, size=[50])
    with pytest.raises(SpecError, match=r"shed.line.end"):
        S.envelope_specs(base, lines=[(1.0, 99.0)])
