"""icecore.sensitivity: the SALib driver (Ishigami), dummy factors, calibration, factor files.

Footprint cases use an explicit small mesh (18 x 5) and tens of pieces: seconds, not minutes.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from icecore.montecarlo.runner import run_study
from icecore.particle.kernels.aero import P_CN_SCALE, P_CP_OFFSET
from icecore.particle.plate import centre_of_pressure, normal_force_coefficient, plate_params
from icecore.sensitivity import (
    Factor,
    FactorError,
    FactorSet,
    default_factors,
    footprint_statistics,
    loads_factors,
    sensitivity,
    study_statistics,
)
from icecore.sensitivity.calibrate import (
    Target,
    TargetSet,
    calibrate,
    load_targets,
    loads_targets,
    thesis_targets_path,
)
from icecore.specs import FlowSpec, PlateSpec, SpecError, StudySpec, WingSpec, save_toml
from icecore.ui.cli import main

SMALL = WingSpec(n_chord=18, n_span=5)


def small_spec(n: int = 40, **kw) -> StudySpec:
    return StudySpec(wing=SMALL, n_trajectories=n, **kw)


# ------------------------------------------------------------------ the SALib driver
ISHIGAMI_S1 = (0.3139, 0.4424, 0.0)
ISHIGAMI_ST = (0.5576, 0.4424, 0.2437)


def ishigami(x, a=7.0, b=0.1):
    return {"f": math.sin(x[0]) + a * math.sin(x[1]) ** 2 + b * x[2] ** 4 * math.sin(x[0])}


def _ishigami_factors():
    return FactorSet(
        tuple(Factor(f"x{i}", "dummy", -math.pi, math.pi) for i in (1, 2, 3))
        + (Factor("noise", "dummy", 0.0, 1.0),)
    )


def test_ishigami_sobol_indices_within_their_confidence_intervals():
    res = sensitivity(ishigami, _ishigami_factors(), "sobol", 1024, seed=3)
    idx = res.indices.set_index("factor")
    assert res.design.n_runs == 1024 * (4 + 2)
    for k, name in enumerate(("x1", "x2", "x3")):
        r = idx.loc[name]
        assert abs(r.S1 - ISHIGAMI_S1[k]) <= max(r.S1_conf, 0.01), (name, r.S1, r.S1_conf)
        assert abs(r.ST - ISHIGAMI_ST[k]) <= max(r.ST_conf, 0.01), (name, r.ST, r.ST_conf)
        assert 0 < r.S1_conf < 0.15 and 0 < r.ST_conf < 0.15
    # a factor that enters nothing gets nothing
    assert abs(idx.loc["noise"].S1) < 1e-12 and abs(idx.loc["noise"].ST) < 1e-12


def test_ishigami_morris_ranks_and_dummy():
    res = sensitivity(ishigami, _ishigami_factors(), "morris", 40, seed=1)
    idx = res.indices.set_index("factor")
    assert idx.loc["noise"].mu_star == 0.0
    assert min(idx.loc[["x1", "x2", "x3"]].mu_star) > 1.0
    # x2 enters additively: its elementary effects do not depend on the others (mu* = |mu| up to sign changes)
    assert idx.loc["x1"].mu == pytest.approx(idx.loc["x1"].mu_star)


def test_sobol_base_must_be_a_power_of_two():
    with pytest.raises(FactorError, match="power of 2"):
        sensitivity(ishigami, _ishigami_factors(), "sobol", 100)


# ------------------------------------------------------------------ factors files
def test_default_factor_set_is_valid_and_documented():
    fs = default_factors()
    assert {
        "k_dm",
        "cn_scale",
        "cp_offset",
        "contact_distance",
        "shed_offset",
        "angle_range",
        "speed_range",
        "span_jitter",
        "plate_length",
        "plate_width",
        "plate_mass",
        "aoa",
        "speed",
        "dummy",
    } <= set(fs.names)
    base = fs.base_values(StudySpec())
    assert base["k_dm"] == 0.1 and base["plate_mass"] == pytest.approx(0.0076)
    for f in fs:
        assert f.description, f.name
        if not f.is_dummy:
            assert f.low <= base[f.name] <= f.high or f.name == "span_jitter", (
                f.name
            )  # ranges bracket the defaults


@pytest.mark.parametrize(
    "text, match",
    [
        (
            '[factors.kdm]\npath = "plate.kdm"\nlow = 0.05\nhigh = 0.2\n',
            r"factor 'kdm'.*names no spec field.*PlateSpec|factor 'kdm'.*plate has no field 'kdm'",
        ),
        (
            '[factors.k]\npath = "plates.k_dm"\nlow = 0.05\nhigh = 0.2\n',
            r"factor 'k'.*no field 'plates'",
        ),
        (
            '[factors.k_dm]\npath = "plate.k_dm"\nlow = 0.05\nhigh = 20\n',
            r"factor 'k_dm'.*high = 20.*PlateSpec.k_dm.*<= 10",
        ),
        (
            '[factors.aoa]\npath = "flow.aoa_deg"\nlow = -40\nhigh = 5\n',
            r"factor 'aoa'.*low = -40.*FlowSpec.aoa_deg.*>= -30",
        ),
        (
            '[factors.k_dm]\npath = "plate.k_dm"\nlow = 0.2\nhigh = 0.1\n',
            r"factor 'k_dm'.*low = 0.2 must be < high",
        ),
        (
            '[factors.foil]\npath = "wing.airfoil"\nlow = 0\nhigh = 1\n',
            r"factor 'foil'.*not a numeric field",
        ),
        ('[factors.p]\npath = "plate"\nlow = 0\nhigh = 1\n', r"factor 'p'.*is a section"),
        (
            '[factors.j]\npath = "sampling.span_jitter"\nlow = 0\nhigh = 2.5\n',
            r"factor 'j'.*high = 2.5.*span_jitter",
        ),
        ('[factors.k_dm]\npath = "plate.k_dm"\nlow = 0.05\n', r"factor 'k_dm': missing 'high'"),
        (
            '[factors.k_dm]\npath = "plate.k_dm"\nlow = 0.05\nhigh = "x"\n',
            r"factor 'k_dm': high = 'x' must be a finite number",
        ),
        (
            '[factors.k_dm]\npath = "plate.k_dm"\nlow = 0.05\nhigh = 0.2\nspread = 1\n',
            r"factor 'k_dm': unknown key",
        ),
        ("[other]\nx = 1\n", r"needs a \[factors.NAME\] table"),
        ("[factors.k_dm\n", r"not valid TOML"),
    ],
)
def test_bad_factors_file_is_a_clear_error(text, match):
    with pytest.raises(FactorError, match=match):
        loads_factors(text)


def test_factor_errors_are_spec_errors_and_cli_reports_them(tmp_path, capsys):
    bad = tmp_path / "f.toml"
    bad.write_text('[factors.k_dm]\npath = "plate.k_dm"\nlow = 0.05\nhigh = 20\n')
    with pytest.raises(SpecError):
        loads_factors(bad.read_text())
    assert main(["sensitivity", "--factors", str(bad), "--dry-run"]) == 2
    assert "factor 'k_dm'" in capsys.readouterr().err


def test_range_checked_against_the_given_spec():
    # mass is refused where the spec gives a density instead
    spec = small_spec(plate=PlateSpec(density=917.0))
    with pytest.raises(FactorError, match="factor 'm'.*mass or density"):
        loads_factors('[factors.m]\npath = "plate.mass"\nlow = 0.004\nhigh = 0.01\n', spec)


# ------------------------------------------------------------------ plate knobs
def test_cn_scale_and_cp_offset_scale_the_laws_and_default_to_the_published_ones():
    plate = PlateSpec()
    p = plate_params(plate, FlowSpec())[0]
    assert p[P_CN_SCALE] == 1.0 and p[P_CP_OFFSET] == 0.25
    a = np.array([10.0, 45.0, 80.0])
    for law in ("lindenburg", "sin"):
        base = normal_force_coefficient(plate.replace(cn_law=law), a)
        np.testing.assert_allclose(
            normal_force_coefficient(plate.replace(cn_law=law, cn_scale=1.3), a),
            1.3 * base,
            rtol=1e-14,
        )
    np.testing.assert_allclose(
        centre_of_pressure(plate.replace(cp_offset=0.1), a),
        0.4 * centre_of_pressure(plate, a),
        rtol=1e-14,
    )
    with pytest.raises(SpecError, match="PlateSpec.cn_scale"):
        PlateSpec(cn_scale=0.0)
    with pytest.raises(SpecError, match="PlateSpec.cp_offset"):
        PlateSpec(cp_offset=0.6)


# ------------------------------------------------------------------ outputs
def test_footprint_statistics_and_standard_errors():
    rng = np.random.default_rng(0)
    y = rng.normal(3.0, 0.5, 400)
    z = np.where(rng.random(400) < 0.3, rng.normal(-1.0, 0.2, 400), rng.normal(1.0, 0.4, 400))
    y[:100] = np.nan
    z[:100] = np.nan
    st = footprint_statistics(y, z, n_struck=80, inlet=(3.0, 1.0, 0.5))
    assert st["crossed_fraction"][0] == 0.75 and st["struck_fraction"][0] == 0.2
    assert st["crossed_fraction"][1] == pytest.approx(math.sqrt(0.75 * 0.25 / 400))
    yc = y[100:]
    assert st["y_mean"] == pytest.approx((yc.mean(), yc.std(ddof=1) / math.sqrt(300)))
    assert st["y_var"][0] == pytest.approx(yc.var())
    zc = z[100:]
    assert st["below_fraction"][0] == pytest.approx(np.mean(zc < 0))
    assert st["z_mean_below"][0] == pytest.approx(zc[zc < 0].mean())
    assert st["z_var_above"][0] == pytest.approx(zc[zc >= 0].var())
    assert 0 < st["ingestion"][0] < 0.75
    empty = footprint_statistics(np.full(5, np.nan), np.full(5, np.nan))
    assert (
        empty["crossed_fraction"][0] == 0
        and math.isnan(empty["y_mean"][0])
        and math.isnan(empty["struck_fraction"][0])
    )


# ------------------------------------------------------------------ studies: CLI, dummy, resume
def test_cli_morris_on_studies_dummy_is_zero_and_resume_reruns_nothing(tmp_path, capsys):
    spec_file = tmp_path / "spec.toml"
    save_toml(small_spec(30), spec_file)
    factors = tmp_path / "factors.toml"
    factors.write_text(
        '[factors.k_dm]\npath = "plate.k_dm"\nlow = 0.03\nhigh = 0.3\n\n'
        '[factors.offset]\npath = "shed.offset"\nlow = 0.005\nhigh = 0.02\n\n'
        '[factors.dummy]\npath = "dummy"\nlow = 0\nhigh = 1\n'
    )
    out = tmp_path / "sa"
    args = [
        "sensitivity",
        str(spec_file),
        "--factors",
        str(factors),
        "--method",
        "morris",
        "--n",
        "2",
        "--out",
        str(out),
        "--no-png",
    ]
    assert main(args) == 0
    text = capsys.readouterr().out
    assert (
        "projected wall time of this design" in text and "Sobol' base 256" in text and "64" in text
    )
    samples = pd.read_parquet(out / "samples.parquet")
    assert len(samples) == 2 * 4 and {
        "k_dm",
        "offset",
        "dummy",
        "crossed_fraction",
        "crossed_fraction_se",
        "z_std",
    } <= set(samples.columns)
    idx = pd.read_csv(out / "indices.csv")
    dummy = idx[idx["factor"] == "dummy"]
    assert len(dummy) and np.all(
        dummy["mu_star"] == 0.0
    )  # common random numbers: exactly no effect
    assert idx[idx["factor"] == "k_dm"]["mu_star"].max() > 0
    assert (out / "report.md").is_file() and (out / "figures" / "indices.html").is_file()
    # every sample is a study in the folder
    folders = sorted((out / "samples").iterdir())
    assert len(folders) == 8 and all((f / "footprints.parquet").is_file() for f in folders)
    # a study killed before its statistics were written is finished from its files; the rest are read back
    (folders[3] / "statistics.json").unlink()
    before = {f: (f / "footprints.parquet").stat().st_mtime_ns for f in folders}
    assert main(args) == 2  # the folder holds a design: --resume is needed
    assert main(args + ["--resume"]) == 0
    assert all((f / "footprints.parquet").stat().st_mtime_ns == before[f] for f in folders)
    again = pd.read_parquet(out / "samples.parquet")
    pd.testing.assert_frame_equal(samples, again)


def test_samples_share_the_piece_seed():
    from icecore.sensitivity import sample_specs

    fs = loads_factors(
        '[factors.k_dm]\npath = "plate.k_dm"\nlow = 0.03\nhigh = 0.3\n[factors.d]\npath = "dummy"\nlow = 0\nhigh = 1\n'
    )
    base = small_spec(10, seed=7)
    specs = sample_specs(base, fs, np.array([[0.05, 0.3], [0.2, 0.9]]))
    assert [s.seed for s in specs] == [7, 7] and [s.plate.k_dm for s in specs] == [0.05, 0.2]


# ------------------------------------------------------------------ calibration
def test_calibration_recovers_k_dm_from_its_own_targets(tmp_path):
    base = small_spec(60)
    truth = 0.15
    st = study_statistics(run_study(base.replace(plate=base.plate.replace(k_dm=truth))))
    names = ["z_mean", "z_std", "y_mean", "y_std", "crossed_fraction"]
    targets = TargetSet(tuple(Target(n, st[n][0]) for n in names), "model at k_dm = 0.15")
    fs = loads_factors('[factors.k_dm]\npath = "plate.k_dm"\nlow = 0.03\nhigh = 0.4\n', base)
    res = calibrate(base, fs, targets, out_dir=tmp_path / "cal", n_start=2, maxfev=14, xatol=0.01)
    lo, hi = res.interval["k_dm"]
    assert lo <= truth <= hi  # within the fit's own chi2_min + 1 interval
    assert abs(res.best["k_dm"] - truth) < 0.25 * (hi - lo) + 0.01
    assert res.label == "calibrated" and res.reachable and res.chi2 < 0.5
    assert (tmp_path / "cal" / "report.md").read_text().count("calibrated") >= 2
    assert StudySpec().plate.k_dm == 0.1  # no default moved


def test_thesis_targets_file_and_bad_targets():
    t = load_targets(thesis_targets_path())
    got = {x.name: x.value for x in t.targets}
    assert got == {
        "z_mean_below": -1.619,
        "z_var_below": 0.1545,
        "z_mean_above": 2.627,
        "z_var_above": 0.282,
        "y_mean": 2.755,
        "y_var": 0.589,
    }
    from icecore.reproduce import THESIS

    for key, name in (
        ("z_mean1", "z_mean_below"),
        ("z_var1", "z_var_below"),
        ("z_mean2", "z_mean_above"),
        ("z_var2", "z_var_above"),
        ("y_mean", "y_mean"),
        ("y_var", "y_var"),
    ):
        assert THESIS[0.0][key][5000] == got[name]
    with pytest.raises(FactorError, match="target 'z_meen'.*not a statistic"):
        loads_targets("[targets.z_meen]\nvalue = 1.0\n")
    with pytest.raises(FactorError, match="se = -1"):
        loads_targets("[targets.y_mean]\nvalue = 1.0\nse = -1\n")


def test_an_output_undefined_in_some_runs_uses_the_trajectories_where_it_is_defined():
    fs = FactorSet(
        (
            Factor("a", "dummy", 0.0, 1.0),
            Factor("b", "dummy", 0.0, 1.0),
            Factor("gate", "dummy", 0.0, 1.0),
        )
    )

    def model(x):  # like a mean z that a study with no crossings cannot form
        return {"f": x[0] + 3.0 * x[1] if x[2] < 0.7 else math.nan, "g": x[0]}

    for method, n in (("morris", 20), ("sobol", 64)):
        res = sensitivity(model, fs, method, n, seed=2)
        f = res.indices[res.indices["output"] == "f"].set_index("factor")
        assert 2 <= f["n_used"].iloc[0] < n
        key = "mu_star" if method == "morris" else "ST"
        assert f.loc["b", key] > f.loc["a", key] > 0
        assert (res.indices[res.indices["output"] == "g"]["n_used"] == n).all()
