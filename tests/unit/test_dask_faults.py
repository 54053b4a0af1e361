"""A Dask worker process killed (SIGKILL) while a study's tasks run: the scheduler
re-runs that worker's tasks on the survivor (and on the replacement the nanny starts),
the study finishes, and its footprints are bitwise those of an undisturbed run."""

from __future__ import annotations

import os
import signal
import time

import pandas as pd
import pytest

distributed = pytest.importorskip("distributed")

from icecore.montecarlo import distributed as D  # noqa: E402
from icecore.montecarlo import runner  # noqa: E402
from icecore.montecarlo import sweep as S  # noqa: E402
from icecore.specs import StudySpec, WingSpec  # noqa: E402

pytestmark = pytest.mark.skipif(not hasattr(signal, "SIGKILL"), reason="needs POSIX signals")

SPEC = StudySpec(
    wing=WingSpec(n_chord=18, n_span=5, chord_spacing="cosine"),
    n_trajectories=64,
    dt=1e-3,
    seed=21,
    velocity_model="exact",
)
CHUNK = 8  # 8 tasks of ~0.3-0.6 s each on one thread


def test_worker_sigkilled_mid_study_then_study_is_identical(tmp_path):
    ref = runner.run_study(SPEC, threads=1)
    with D.local_client(n_workers=2) as client:  # a LocalCluster: 2 worker processes under nannies
        D.warm_workers(client)
        pids = client.run(
            os.getpid
        )  # worker address -> pid of the worker process (a nanny's child)
        victim_addr, victim = sorted(pids.items())[0]
        state = {"killed_at": None, "busy": None}

        def progress(done: int, total: int) -> None:
            # After the first chunk has come back, with the other tasks queued or running.
            if state["killed_at"] is None and 0 < done < total:
                state["busy"] = client.processing(workers=[victim_addr]).get(victim_addr, ())
                os.kill(victim, signal.SIGKILL)
                state["killed_at"] = done

        t0 = time.monotonic()
        res = D.run_study(
            SPEC, client, chunk_size=CHUNK, results_dir=tmp_path / "run", progress=progress
        )
        elapsed = time.monotonic() - t0
        survivors = client.run(os.getpid)

    assert state["killed_at"] is not None and state["killed_at"] < SPEC.n_trajectories
    assert state["busy"], "the killed worker had no task in hand: the test would not show a re-run"
    assert victim not in survivors.values()  # the process really died
    assert res.complete, res
    pd.testing.assert_frame_equal(res.footprints, ref.footprints, check_exact=True)
    saved = runner.load_study(tmp_path / "run")
    pd.testing.assert_frame_equal(saved.footprints, ref.footprints, check_exact=True)
    assert elapsed < 240


def _free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class _Cluster:
    """``dask scheduler`` and ``dask worker`` processes on 127.0.0.1 (what a user starts by
    hand on a cluster), so the scheduler can be killed on its own."""

    def __init__(self, log_dir):
        import subprocess
        import sys
        from pathlib import Path

        port = _free_port()
        self.address = f"tcp://127.0.0.1:{port}"
        dask = [sys.executable, "-m", "distributed.cli.dask_scheduler"]
        log = open(Path(log_dir) / f"cluster-{port}.log", "wb")
        self.scheduler = subprocess.Popen(
            [*dask, "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
            stdout=log,
            stderr=log,
        )
        self.workers = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "distributed.cli.dask_worker",
                self.address,
                "--nworkers",
                "2",
                "--nthreads",
                "1",
                "--no-dashboard",
            ],
            stdout=log,
            stderr=log,
        )
        from distributed import Client

        with Client(self.address, timeout=60) as c:
            c.wait_for_workers(2, timeout=120)

    def close(self):
        for p in (self.workers, self.scheduler):
            if p.poll() is None:
                p.kill()
            p.wait(timeout=30)


def test_scheduler_killed_mid_sweep_then_resume_from_the_folder(tmp_path):
    """The scheduler dies while a sweep runs: the sweep stops with an error (nothing half
    saved as a finished case), and the same call with ``resume=True`` on a new cluster
    reads back the chunks already written and finishes bitwise equal to undisturbed runs."""
    out = tmp_path / "sweep"
    first = _Cluster(tmp_path)
    state = {}

    def progress(done: int, total: int) -> None:
        if not state and done >= 2 * CHUNK:
            os.kill(first.scheduler.pid, signal.SIGKILL)
            state["killed_at"] = done

    try:
        with pytest.raises(Exception, match="(?i)cancel|lost|closed|connect") as err:
            S.run_sweep(
                SPEC,
                aoa_deg=[3.0, 5.0],
                n=[32, 64],
                client=first.address,
                chunk_size=CHUNK,
                out_dir=out,
                progress=progress,
            )
    finally:
        first.close()
    assert state, err.value
    written = sorted(out.glob("*/chunks/chunk-*.parquet"))
    assert 2 <= len(written) < 2 * SPEC.n_trajectories // CHUNK
    for case in out.iterdir():
        if case.is_dir():
            with pytest.raises(FileNotFoundError, match="meta.json"):
                runner.load_study(case)  # no case folder claims to be a finished study
    stamps = {p: p.stat().st_mtime_ns for p in written}

    second = _Cluster(tmp_path)
    try:
        res = S.run_sweep(
            SPEC, aoa_deg=[3.0, 5.0], n=[32, 64], client=second.address, out_dir=out, resume=True
        )
    finally:
        second.close()
    assert all(p.stat().st_mtime_ns == t for p, t in stamps.items())  # read back, not flown again
    assert sorted(res) == [(3.0, 0.0, 32), (3.0, 0.0, 64), (5.0, 0.0, 32), (5.0, 0.0, 64)]
    for (aoa, _, n), r in res.items():
        ref = runner.run_study(
            SPEC.replace(n_trajectories=n, flow=SPEC.flow.replace(aoa_deg=aoa)), threads=1
        )
        pd.testing.assert_frame_equal(r.footprints, ref.footprints, check_exact=True)
        pd.testing.assert_frame_equal(
            runner.load_study(out / S.case_name(aoa, 0.0, n)).footprints,
            ref.footprints,
            check_exact=True,
        )
