"""A real ``icecore run`` killed with SIGKILL half-way, then ``icecore run --resume``: the
final footprints are bitwise those of an uninterrupted run, and the chunks written before
the kill are reused, not flown again."""

import os
import signal
import subprocess
import sys
import time

import pandas as pd
import pytest

from icecore.montecarlo.runner import load_study, run_study
from icecore.specs import StudySpec, WingSpec, save_toml

pytestmark = pytest.mark.skipif(not hasattr(signal, "SIGKILL"), reason="needs POSIX signals")

SPEC = StudySpec(
    wing=WingSpec.thesis_mesh(), n_trajectories=480, dt=1e-3, seed=5, velocity_model="exact"
)
CHUNK = 24  # 20 chunks of ~35 ms each on one thread
KILL_AFTER = 5  # chunks on disk when the kill is sent (a quarter of the run)


def _cmd(toml, out, *extra):
    return [
        sys.executable,
        "-m",
        "icecore.ui.cli",
        "run",
        str(toml),
        "--out",
        str(out),
        "--chunk-size",
        str(CHUNK),
        "--threads",
        "1",
        "--no-figures",
        *extra,
    ]


def test_sigkill_mid_run_then_resume_is_identical(tmp_path):
    toml = tmp_path / "spec.toml"
    save_toml(SPEC, toml)
    out = tmp_path / "run"
    chunks = out / "chunks"
    log = open(tmp_path / "first.log", "wb")
    proc = subprocess.Popen(_cmd(toml, out), stdout=log, stderr=subprocess.STDOUT)
    killed_at = None
    deadline = time.monotonic() + 180
    try:
        while proc.poll() is None and time.monotonic() < deadline:
            done = sorted(chunks.glob("chunk-*.parquet")) if chunks.is_dir() else []
            if len(done) >= KILL_AFTER and not (out / "footprints.parquet").exists():
                os.kill(proc.pid, signal.SIGKILL)
                killed_at = len(done)
                break
            time.sleep(0.005)
    finally:
        if proc.poll() is None and killed_at is None:
            proc.kill()
        proc.wait(timeout=30)
        log.close()
    assert killed_at is not None, (tmp_path / "first.log").read_text(errors="replace")[-2000:]
    assert proc.returncode == -signal.SIGKILL
    assert not (out / "footprints.parquet").exists() and not (out / "meta.json").exists()
    saved = {p.name: p.stat().st_mtime_ns for p in chunks.glob("chunk-*.parquet")}
    n_chunks = -(-SPEC.n_trajectories // CHUNK)
    assert 1 <= len(saved) < n_chunks, f"{len(saved)} of {n_chunks} chunks on disk after the kill"

    p = subprocess.run(_cmd(toml, out, "--resume"), capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr[-2000:]
    assert {q.name for q in chunks.glob("chunk-*.parquet")} >= set(saved)
    for name, mtime in saved.items():  # read back, not flown again
        assert (chunks / name).stat().st_mtime_ns == mtime

    resumed = load_study(out)
    assert resumed.complete and resumed.spec == SPEC
    uninterrupted = run_study(SPEC)  # in-process, default chunk size and threads
    pd.testing.assert_frame_equal(resumed.footprints, uninterrupted.footprints, check_exact=True)
    print(
        f"\nkilled after {len(saved)}/{n_chunks} chunks ({len(saved) * CHUNK} of {SPEC.n_trajectories} pieces); "
        f"resumed run bitwise equal to an uninterrupted one"
    )
