"""Hostile input to the real command line (``python -m icecore.ui.cli`` in subprocesses): exit
status 2 and one ``icecore: error: ...`` line on stderr, never a traceback.

The subprocesses start at once (module fixture) so the suite waits for the slowest, not the sum.
"""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from icecore.specs import StudySpec, WingSpec, save_toml

OK_SPEC = StudySpec(wing=WingSpec.thesis_mesh(), n_trajectories=4, dt=1e-3, velocity_model="exact")


def _files(d: Path) -> dict[str, Path]:
    f = {}
    f["ok"] = d / "ok.toml"
    save_toml(OK_SPEC, f["ok"])
    f["bad_value"] = d / "bad_value.toml"
    f["bad_value"].write_text("[StudySpec]\nn_trajectories = -5\n")
    f["not_utf8"] = d / "not_utf8.toml"
    f["not_utf8"].write_bytes(b"\xff\xfe[StudySpec]\n")
    f["not_toml"] = d / "not_toml.toml"
    f["not_toml"].write_text("[StudySpec\nn = ")
    f["huge"] = d / "huge.toml"
    f["huge"].write_text("[StudySpec]\n" + "#" * 1_100_000 + "\n")
    f["garbage_dat"] = d / "garbage.dat"
    f["garbage_dat"].write_text("this is not\nan airfoil\n1 2 3\n")
    f["dat_spec"] = d / "dat.toml"
    f["dat_spec"].write_text(
        f'[StudySpec]\nn_trajectories = 2\ndt = 1e-3\nvelocity_model = "exact"\n[StudySpec.wing]\nairfoil = "{f["garbage_dat"]}"\n'
    )
    f["missing_dat"] = d / "missing_dat.toml"
    f["missing_dat"].write_text(
        '[StudySpec]\nn_trajectories = 2\n[StudySpec.wing]\nairfoil = "no/such/file.dat"\n'
    )
    f["self_key"] = d / "self.toml"
    f["self_key"].write_text("[StudySpec]\nself = 1\n")
    f["deep"] = d / "deep.toml"
    f["deep"].write_text("[StudySpec]\nx = " + "[" * 5000 + "]" * 5000 + "\n")
    f["a_dir"] = d / "dir.toml"
    f["a_dir"].mkdir()
    f["used_out"] = d / "used"
    (f["used_out"] / "chunks").mkdir(parents=True)
    (f["used_out"] / "run.json").write_text('{"spec_toml": "[StudySpec]\\n", "chunk_size": 16}')
    f["broken_out"] = d / "broken"
    f["broken_out"].mkdir()
    (f["broken_out"] / "run.json").write_text("{ torn write")
    return f


# name -> (argv built from the files, words the message must hold)
CASES = {
    "bad-value": (lambda f: ["run", f["bad_value"]], "n_trajectories"),
    "negative-n": (lambda f: ["run", f["ok"], "--n", "-3"], "n_trajectories"),
    "nan-dt": (lambda f: ["run", f["ok"], "--dt", "nan"], "dt"),
    "aoa-out-of-range": (lambda f: ["run", f["ok"], "--aoa", "95"], "aoa_deg"),
    "not-toml": (lambda f: ["run", f["not_toml"]], "TOML"),
    "not-utf8": (lambda f: ["run", f["not_utf8"]], "utf-8"),
    "huge-toml": (lambda f: ["run", f["huge"]], "limit"),
    "garbage-dat": (
        lambda f: ["run", f["dat_spec"], "--no-figures", "--out", f["ok"].parent / "o1"],
        "garbage.dat",
    ),
    "out-holds-a-run": (
        lambda f: ["run", f["ok"], "--out", f["used_out"], "--no-figures"],
        "resume",
    ),
    "sweep-aoa": (lambda f: ["sweep", f["ok"], "--aoa", "0", "45"], "aoa_deg"),
    "sweep-n": (lambda f: ["sweep", f["ok"], "--n", "0"], "n_trajectories"),
    "sweep-workers": (lambda f: ["sweep", f["ok"], "--workers", "0"], "workers"),
    "sweep-no-scheduler": (
        lambda f: ["sweep", f["ok"], "--scheduler", "tcp://127.0.0.1:1", "--connect-timeout", "1"],
        "scheduler",
    ),
    "sweep-bad-scheme": (lambda f: ["sweep", f["ok"], "--scheduler", "gopher://x:1"], "scheduler"),
    "sweep-missing-spec": (lambda f: ["sweep", "no/such/spec.toml"], "spec.toml"),
    "sweep-not-utf8": (lambda f: ["sweep", f["not_utf8"]], "not_utf8.toml"),
    "missing-spec": (lambda f: ["run", "no/such/spec.toml"], "spec.toml"),
    "spec-is-a-dir": (lambda f: ["run", f["a_dir"]], "dir.toml"),
    "missing-dat": (
        lambda f: ["run", f["missing_dat"], "--no-figures", "--out", f["ok"].parent / "o2"],
        "file.dat",
    ),
    "self-key": (lambda f: ["run", f["self_key"]], "self"),
    "deep-toml": (lambda f: ["run", f["deep"]], "TOML"),
    "resume-torn-run-json": (
        lambda f: ["run", f["ok"], "--out", f["broken_out"], "--resume", "--no-figures"],
        "run.json",
    ),
    "chunk-size-0": (
        lambda f: [
            "run",
            f["ok"],
            "--chunk-size",
            "0",
            "--no-figures",
            "--out",
            f["ok"].parent / "o3",
        ],
        "chunk_size",
    ),
    "sweep-chunk-size-0": (lambda f: ["sweep", f["ok"], "--chunk-size", "0"], "chunk_size"),
}
# Cases that fail because of a bug in a file this suite's owner does not edit:
# name -> reason (the test is then xfail(strict=True)).  None open.
XFAIL: dict[str, str] = {}


# A handful run as real subprocesses (the real entry point, the real exit status); the rest
# through cli.main(argv) in this process, which is the same code without the start-up cost.
SUBPROCESS = [
    "bad-value",
    "not-utf8",
    "garbage-dat",
    "sweep-no-scheduler",
    "missing-spec",
    "self-key",
]


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    return _files(tmp_path_factory.mktemp("cli"))


@pytest.fixture(scope="module")
def subprocess_outcomes(files):
    d = files["ok"].parent
    env = {**os.environ, "PYTHONWARNINGS": "ignore"}
    procs = {}
    for name in SUBPROCESS:
        cmd = [sys.executable, "-m", "icecore.ui.cli", *[str(a) for a in CASES[name][0](files)]]
        procs[name] = subprocess.Popen(
            cmd, cwd=d, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        )
    out = {}
    for name, p in procs.items():
        try:
            stdout, stderr = p.communicate(timeout=180)
        except subprocess.TimeoutExpired:
            p.kill()
            stdout, stderr = p.communicate()
            stderr += "\n(hung: killed after 180 s)"
        out[name] = (p.returncode, stderr)
    return out


def _in_process(files, name, capsys, monkeypatch):
    from icecore.ui import cli

    monkeypatch.chdir(files["ok"].parent)
    try:
        rc = cli.main([str(a) for a in CASES[name][0](files)])
    except SystemExit as exc:  # argparse
        rc = exc.code
    except BaseException as exc:  # what would have been a traceback
        return 1, f"Traceback (most recent call last):\n  (in-process) {type(exc).__name__}: {exc}"
    return rc, capsys.readouterr().err


def _param(n):
    return (
        pytest.param(n, marks=pytest.mark.xfail(strict=True, reason=XFAIL[n])) if n in XFAIL else n
    )


@pytest.mark.parametrize("name", [_param(n) for n in CASES])
def test_hostile_cli_input_exits_2_with_one_line(
    files, subprocess_outcomes, capsys, monkeypatch, name
):
    if name in SUBPROCESS:
        rc, stderr = subprocess_outcomes[name]
    else:
        rc, stderr = _in_process(files, name, capsys, monkeypatch)
    lines = [ln for ln in stderr.splitlines() if ln.startswith("icecore: error:")]
    assert "Traceback" not in stderr, stderr[-1500:]
    assert rc == 2, (rc, stderr[-1500:])
    assert len(lines) == 1, stderr[-1500:]
    assert CASES[name][1].lower() in lines[0].lower(), lines[0]
    assert stderr.strip().splitlines()[-1] == lines[0]  # the error is the last thing said
