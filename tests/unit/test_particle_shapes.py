"""Pieces that are not plates: the sphere's drag against ``fluids``, the rod's cross-flow
strips against their closed forms and White's Table 7.3, the disc against Hoerner, mass
from ice density, size draws, spec checks and TOML round-trips.

References: ``fluids.drag`` (Clift, Grace & Weber 1978; Morrison 2013; Barati et al. 2014);
White, *Fluid Mechanics* (7th ed., 2011), Table 7.3 (after Hoerner, *Fluid-Dynamic Drag*,
1965); ISO 12494:2001 Table 1 (ice densities); docs/physics.md, "Pieces that are not plates".
"""

from __future__ import annotations

import math

import fluids.drag
import numpy as np
import pytest
from scipy import stats

import icecore as ic
from icecore.montecarlo.sampling import sample, size_scale
from icecore.particle.kernels import aero
from icecore.particle.shapes import (
    axial_cylinder_cd,
    finite_cylinder_factor,
    piece_params,
    piece_tables,
)
from icecore.specs import ICE_DENSITY, SpecError, dumps_toml, loads_toml

AIR = ic.FlowSpec(speed=20.0, aoa_deg=0.0, density=1.2, gravity=9.81)
RHO = 1.2


def _chunk(**kw):
    piece = ic.ChunkSpec(**kw)
    p = piece_params(piece, AIR)[0]
    ta, tb, tcn = piece_tables(piece)
    return piece, p, ta, tb, tcn


@pytest.mark.parametrize("law", ["Clift", "Morrison", "Barati_high"])
def test_sphere_cd_follows_the_fluids_correlation(law):
    # the kernel interpolates a table of fluids' own function: within 1e-4 of it anywhere
    # in the correlation's range (a smooth C_D(log Re) at 500 points a decade; Morrison and
    # Barati's drag crisis is the steepest part)
    _, _, ta, _, tcn = _chunk(cd_law=law)
    f = fluids.drag.drag_sphere_correlations[law][0]
    for re in np.geomspace(1.3e-2, 9.9e5, 397):
        ref = f(float(re))
        assert aero.sphere_cd(re, ta, tcn) == pytest.approx(ref, rel=1e-4), re
    # Stokes below the table: C_D = 24 / Re exactly
    assert aero.sphere_cd(1e-4, ta, tcn) == 24.0 / 1e-4


def test_sphere_drag_is_along_the_wind_with_its_magnitude():
    piece, p, ta, tb, tcn = _chunk(diameter=0.03)
    u = np.array([12.0, -5.0, 7.0])
    v = float(np.linalg.norm(u))
    re = RHO * v * 0.03 / piece.air_viscosity
    cd = fluids.drag.drag_sphere(re, Method="Clift")
    out = aero.piece_loads(*u, 3.0, -2.0, 1.0, p, ta, tb, tcn, RHO)
    f = np.array(out[:3])
    assert np.allclose(f, 0.5 * RHO * v * u * math.pi * 0.03**2 / 4 * cd, rtol=1e-4)
    assert out[3:6] == (0.0, 0.0, 0.0)  # a sphere: no moment
    # Stokes's 3 pi mu d V at a vanishing wind, and nothing at none
    tiny = np.array([1e-9, 0.0, 0.0])
    f0 = aero.piece_loads(*tiny, 0.0, 0.0, 0.0, p, ta, tb, tcn, RHO)[0]
    assert f0 == pytest.approx(3 * math.pi * piece.air_viscosity * 0.03 * 1e-9, rel=1e-12)
    assert aero.piece_loads(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, p, ta, tb, tcn, RHO)[:3] == (0.0,) * 3


def test_rod_cross_flow_drag_is_whites_finite_cylinder():
    # a rod of L/d = 5 across the wind: D = 0.5 rho U² d L C_D with C_D = 1.2 x 0.74
    # (White 2011, Table 7.3: L/d = 5 gives 0.74 of the infinite cylinder's drag)
    rod = ic.RodSpec(length=0.05, diameter=0.01)
    p = piece_params(rod, AIR)[0]
    z = np.zeros(1)
    fx, fy, fz, mx, my, mz, _, _ = aero.piece_loads(0.0, 0.0, -15.0, 0, 0, 0, p, z, z, z[None], RHO)
    assert fz == pytest.approx(-0.5 * RHO * 225.0 * 0.01 * 0.05 * 1.2 * 0.74, rel=1e-13)
    assert (fx, fy) == (0.0, 0.0) and abs(my) < 1e-18 and abs(mz) < 1e-18
    # yawed 30 deg from the axis: the cross-flow principle's normal force ~ sin² of it,
    # along the cross-flow direction, plus the axial drag on the end area (White Table 7.3,
    # blunt cylinder in axial flow, L/d = 5 between 4 (0.87) and 8 (0.99): 0.90)
    a = math.radians(30.0)
    fx, fy, fz, *_ = aero.piece_loads(
        15 * math.cos(a), 15 * math.sin(a), 0.0, 0, 0, 0, p, z, z, z[None], RHO
    )
    assert fy == pytest.approx(
        0.5 * RHO * (15 * math.sin(a)) ** 2 * 0.01 * 0.05 * 1.2 * 0.74, rel=1e-13
    )
    assert fx == pytest.approx(
        0.5 * RHO * (15 * math.cos(a)) ** 2 * math.pi * 1e-4 / 4 * 0.90, rel=1e-13
    )
    assert fz == 0.0


def test_rod_spin_damping_is_the_strip_integral():
    # a rod spinning at Q about its centre in still air: strips at s feel v_n = Q s, so
    # M_y = -0.5 rho d C Q|Q| (integral of s² |s| ds over the length) = -0.5 rho d C Q|Q| L⁴/32
    rod = ic.RodSpec(length=0.2, diameter=0.01)
    p = piece_params(rod, AIR)[0]
    z = np.zeros(1)
    c = p[aero.P_CD_CROSS]
    _, _, fz, _, my, mz, _, _ = aero.piece_loads(
        0.0, 0.0, 0.0, 0.0, 30.0, 0.0, p, z, z, z[None], RHO
    )
    ref = -0.5 * RHO * 0.01 * c * 900.0 * 0.2**4 / 32.0
    # 8 Gauss points on a |s|³ integrand (not a polynomial): quadrature error below 1 %
    assert my == pytest.approx(ref, rel=1e-2)
    assert abs(fz) < 1e-15 and mz == 0.0
    _, _, _, _, _, mz, _, _ = aero.piece_loads(
        0.0, 0.0, 0.0, 0.0, 0.0, -30.0, p, z, z, z[None], RHO
    )
    assert mz == pytest.approx(-ref, rel=1e-2)  # R < 0: a positive moment brakes it


def test_white_table_7_3_points():
    assert finite_cylinder_factor([1, 2, 5, 10, 20, 40]) == pytest.approx(
        [0.63, 0.68, 0.74, 0.82, 0.90, 0.98]
    )
    assert finite_cylinder_factor(1e9) == pytest.approx(1.0, abs=1e-8)
    assert axial_cylinder_cd([0.5, 1, 2, 4, 8]) == pytest.approx([1.15, 0.90, 0.85, 0.87, 0.99])


def test_disc_normal_force_is_hoerners_disc_at_90_deg():
    # Hoerner (Fluid-Dynamic Drag, 1965, 3-16): a disc normal to the flow, C_D = 1.17; the
    # Lindenburg law at the disc's aspect ratio 4/pi gives 1.18, within 1 %
    disc = ic.DiscSpec(diameter=0.1, thickness=0.003)
    p = piece_params(disc, AIR)[0]
    z = np.zeros(1)
    fz = aero.piece_loads(0.0, 0.0, 10.0, 0, 0, 0, p, z, z, z[None], RHO)[2]
    cn = fz / (0.5 * RHO * 100.0 * math.pi * 0.01 / 4)
    assert cn == pytest.approx(1.17, rel=0.01)
    assert cn == pytest.approx(2 * (1 - 0.41 * (1 - math.exp(-17 * math.pi / 4))), rel=1e-13)
    # the 'sin' law: cn90 sin alpha, its force along the normal, pushing with the wind
    p = piece_params(disc.replace(cn_law="sin"), AIR)[0]
    a = math.radians(20.0)
    out = aero.piece_loads(
        -10 * math.cos(a), 0.0, -10 * math.sin(a), 0, 0, 0, p, z, z, z[None], RHO
    )
    assert out[:2] == (0.0, 0.0)
    assert out[2] == pytest.approx(
        -0.5 * RHO * 100 * math.pi * 0.01 / 4 * 1.17 * math.sin(a), rel=1e-13
    )


def test_disc_centre_of_pressure_and_damping():
    disc = ic.DiscSpec(diameter=0.1, thickness=0.003, moment_law="none")
    p = piece_params(disc, AIR)[0]
    # wind from -x at a small alpha: the centre of pressure ~ cp_offset d upwind (x < 0),
    # so the normal force (+z) lifts the upwind edge (M_y = -x_cp F > 0): the disc turns
    # broadside to the wind, as a plate does
    a = math.radians(1e-6)
    fz, mx, my = aero.disc_loads(10 * math.cos(a), 0.0, 10 * math.sin(a), 0.0, 0.0, p, RHO)
    assert my == pytest.approx(0.25 * 0.1 * fz, rel=1e-6) and my > 0 and mx == 0.0
    # at 90 deg the centre of pressure is the centre: no moment
    assert aero.disc_loads(0.0, 0.0, 10.0, 0.0, 0.0, p, RHO)[1:] == (0.0, 0.0)
    # damping brakes the spin about both in-plane axes
    p = piece_params(disc.replace(moment_law="damping"), AIR)[0]
    _, mx, my = aero.disc_loads(0.0, 0.0, 10.0, 5.0, -5.0, p, RHO)
    assert mx == pytest.approx(-0.1 * 0.5 * RHO * 10 * 0.1**4 * 5.0 / 0.8, rel=1e-13)
    assert my == pytest.approx(-mx, rel=1e-13)


def test_the_plate_is_flown_by_its_own_law_through_piece_loads():
    plate = ic.PlateSpec()
    p = piece_params(plate, AIR)[0]
    assert p[aero.P_SHAPE] == aero.SHAPE_PLATE and np.all(p[aero.P_SHAPE :] == 0.0)
    ta, tb, tcn = piece_tables(plate)
    u = (8.0, 3.0, -4.0, 1.0, 2.0, 0.5)
    fz, mx, my, mz, a, b = aero.aero_loads(*u, p, ta, tb, tcn, RHO)
    assert aero.piece_loads(*u, p, ta, tb, tcn, RHO) == (0.0, 0.0, fz, mx, my, mz, a, b)


def test_mass_from_ice_density():
    # ISO 12494:2001 Table 1: glaze 900 kg/m³; hard rime 600-900; soft rime 200-600
    d = 0.04
    assert ic.ChunkSpec(diameter=d).mass_kg == pytest.approx(900.0 * math.pi * d**3 / 6, rel=1e-15)
    assert ic.ChunkSpec(diameter=d, ice="soft_rime").mass_kg == pytest.approx(
        400.0 * math.pi * d**3 / 6
    )
    rod = ic.RodSpec(length=0.1, diameter=0.02, density=800.0)
    assert rod.mass_kg == pytest.approx(800.0 * math.pi * 0.01**2 * 0.1)
    assert ic.DiscSpec(mass=0.05).mass_kg == 0.05
    assert set(ICE_DENSITY) == {"glaze", "hard_rime", "soft_rime"}
    with pytest.raises(SpecError, match=r"ChunkSpec.density .*give mass or density, not both"):
        ic.ChunkSpec(mass=0.01, density=900.0)


def test_inertias_are_the_solids_closed_forms():
    rod = ic.RodSpec(length=0.1, diameter=0.02)
    p = piece_params(rod, AIR)[0]
    m = rod.mass_kg
    assert p[aero.P_IX] == pytest.approx(m * 0.02**2 / 8)
    assert p[aero.P_IY] == pytest.approx(m * (3 * 0.01**2 + 0.1**2) / 12)
    assert tuple(p[[aero.P_IX, aero.P_IY, aero.P_IZ]]) == pytest.approx(rod.inertia)
    disc = ic.DiscSpec()
    p = piece_params(disc, AIR)[0]
    assert tuple(p[[aero.P_IX, aero.P_IY, aero.P_IZ]]) == pytest.approx(disc.inertia)
    ch = ic.ChunkSpec()
    assert piece_params(ch, AIR)[0, aero.P_IX] == pytest.approx(0.4 * ch.mass_kg * 0.015**2)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (
            dict(shape="rod", length=0.01, diameter=0.02),
            r"RodSpec.diameter = 0.02: must be <= length",
        ),
        (
            dict(shape="rod", length=1.0, diameter=0.01),
            r"RodSpec.length = 1.0: must be <= 50 diameters",
        ),
        (
            dict(shape="disc", diameter=0.1, thickness=0.05),
            r"DiscSpec.thickness = 0.05: must be <= diameter / 4",
        ),
        (dict(shape="chunk", diameter=-1.0), r"diameter = -1.0: must be > 0"),
        (dict(shape="chunk", cd_law="Stokes"), r"cd_law"),
        (dict(shape="shell"), r"shape must be one of 'plate', 'chunk', 'rod', 'disc'"),
    ],
)
def test_bad_pieces_name_the_field(kwargs, match):
    with pytest.raises(SpecError, match=match):
        ic.StudySpec(plate=kwargs)


@pytest.mark.parametrize(
    "piece",
    [
        ic.PlateSpec(),
        ic.ChunkSpec(diameter=0.05, ice="hard_rime"),
        ic.RodSpec(),
        ic.DiscSpec(cn_law="sin"),
    ],
)
def test_every_shape_round_trips_through_toml(piece):
    spec = ic.StudySpec(
        plate=piece, sampling=ic.SamplingSpec(size=ic.SizeSpec(distribution="uniform"))
    )
    back = loads_toml(dumps_toml(spec))
    assert back == spec and type(back.plate) is type(piece)
    assert loads_toml(dumps_toml(piece)) == piece
    if isinstance(piece, ic.PlateSpec):
        assert "shape" not in dumps_toml(ic.StudySpec(plate=piece))  # the plate's TOML as it was


def test_size_draws_follow_scipy_and_each_pieces_own_stream():
    u = np.linspace(0.0, 0.999, 50)
    uni = ic.SizeSpec(distribution="uniform", low=0.5, high=1.5)
    assert np.allclose(size_scale(uni, u), stats.uniform(0.5, 1.0).ppf(u))
    logn = ic.SizeSpec(distribution="lognormal", median=1.0, sigma=0.4, low=0.25, high=4.0)
    x = size_scale(logn, u)
    d = stats.lognorm(0.4)
    lo, hi = d.cdf(0.25), d.cdf(4.0)
    # the truncated lognormal's CDF at the draws is the draws (a quantile transform)
    assert np.allclose((d.cdf(x) - lo) / (hi - lo), u, atol=1e-12)
    assert size_scale(logn, np.array([0.5]))[0] == pytest.approx(1.0, rel=1e-12)  # symmetric cut
    spec = ic.StudySpec(
        plate=ic.ChunkSpec(), sampling=ic.SamplingSpec(size=logn), n_trajectories=40
    )
    whole = sample(spec, 0, 40)
    part = sample(spec, 17, 40)
    assert np.array_equal(whole.sizes[17:], part.sizes) and np.array_equal(
        whole.masses[17:], part.masses
    )
    scale = whole.sizes[:, 0] / 0.03
    assert np.allclose(whole.masses, ic.ChunkSpec().mass_kg * scale**3, rtol=1e-14)
    with pytest.raises(
        SpecError, match="SamplingSpec.size_jitter = 0.1: must be 0 when size is given"
    ):
        ic.SamplingSpec(size=logn, size_jitter=0.1)
    with pytest.raises(SpecError, match=r"SizeSpec.high = 0.5: must be > low"):
        ic.SizeSpec(low=0.5, high=0.5)


def test_sensitivity_varies_a_shapes_fields():
    from icecore.sensitivity.factors import FactorError, loads_factors

    text = """
[factors.d]
path = "plate.diameter"
low = 0.02
high = 0.05

[factors.m]
path = "plate.mass"
low = 0.005
high = 0.05
"""
    spec = ic.StudySpec(plate=ic.ChunkSpec())
    fs = loads_factors(text, spec)
    assert fs.base_values(spec) == {"d": 0.03, "m": pytest.approx(ic.ChunkSpec().mass_kg)}
    moved = fs.apply(spec, [0.04, 0.02])
    assert moved.plate == ic.ChunkSpec(diameter=0.04, mass=0.02)
    # a plate has no diameter: the factor names the field the base spec's piece lacks
    with pytest.raises(FactorError, match=r"PlateSpec.diameter .* is not a known field"):
        loads_factors(text, ic.StudySpec())


def test_reproduce_stays_on_the_thesis_plate():
    from icecore import reproduce

    for aoa, sweep, mesh in ((5.0, 0.0, False), (13.0, 30.0, True)):
        assert reproduce._spec(aoa, sweep, 100, thesis_mesh=mesh).plate == ic.PlateSpec()


def test_cli_run_takes_the_shape(tmp_path):
    from icecore.ui.cli import _study_from_args, build_parser

    parser = build_parser()
    spec = _study_from_args(parser.parse_args(["run", "--shape", "rod", "-n", "10"]))
    assert spec.plate == ic.RodSpec() and spec.n_trajectories == 10
    # a TOML's piece of that shape is kept; another shape's defaults replace it
    path = tmp_path / "s.toml"
    ic.save_toml(ic.StudySpec(plate=ic.DiscSpec(diameter=0.2)), path)
    assert (
        _study_from_args(parser.parse_args(["run", str(path), "--shape", "disc"])).plate.diameter
        == 0.2
    )
    assert (
        _study_from_args(
            parser.parse_args(["run", str(path), "--aoa", "8", "--shape", "plate"])
        ).plate
        == ic.PlateSpec()
    )
    assert _study_from_args(parser.parse_args(["run", str(path)])).plate == ic.DiscSpec(
        diameter=0.2
    )
    with pytest.raises(SystemExit):
        parser.parse_args(["run", "--shape", "shell"])


def test_lambs_spheroid_coefficients():
    # Lamb, Hydrodynamics (1932) section 373: k1 = a0 / (2 - a0), k2 = b0 / (2 - b0) with
    # a0 + 2 b0 = 2 for every spheroid; a sphere has k1 = k2 = 1/2, a slender body k1 -> 0,
    # k2 -> 1; and k2 - k1 grows with the fineness
    from icecore.particle.shapes import spheroid_inertia_coefficients

    f = np.array([1.0001, 1.5, 2.0, 4.0, 6.0, 10.0, 1e4])
    k1, k2 = spheroid_inertia_coefficients(f)
    a0, b0 = 2 * k1 / (1 + k1), 2 * k2 / (1 + k2)
    assert np.allclose(a0 + 2 * b0, 2.0, atol=1e-9)
    assert k1[0] == pytest.approx(0.5, abs=1e-4) and k2[0] == pytest.approx(0.5, abs=1e-4)
    assert k1[-1] == pytest.approx(0.0, abs=1e-6) and k2[-1] == pytest.approx(1.0, abs=1e-6)
    assert np.all(np.diff(k2 - k1) > 0)


def test_rod_munk_moment_turns_it_broadside():
    # Munk (NACA Report 184, 1924): M = 0.5 rho V² Vol (k2 - k1) sin 2 alpha, turning a
    # yawed body of revolution broadside; off by default
    rod = ic.RodSpec(length=0.06, diameter=0.01, munk_moment=True)
    p = piece_params(rod, AIR)[0]
    z = np.zeros(1)
    a, v = math.radians(25.0), 12.0
    # wind from -x and from below (w > 0): the x axis turns away from it, to -z (M_y > 0)
    out = aero.piece_loads(v * math.cos(a), 0.0, v * math.sin(a), 0, 0, 0, p, z, z, z[None], RHO)
    vol = math.pi * 0.01**2 / 4 * 0.06
    from icecore.particle.shapes import spheroid_inertia_coefficients

    k1, k2 = spheroid_inertia_coefficients(6.0)
    assert out[4] == pytest.approx(
        0.5 * RHO * v * v * vol * float(k2 - k1) * math.sin(2 * a), rel=1e-12
    )
    assert out[4] > 0 and out[5] == 0.0
    out = aero.piece_loads(v * math.cos(a), v * math.sin(a), 0.0, 0, 0, 0, p, z, z, z[None], RHO)
    assert out[5] < 0 and out[4] == 0.0  # a wind toward +y turns x to -y
    plain = piece_params(rod.replace(munk_moment=False), AIR)[0]
    assert plain[aero.P_MUNK] == 0.0
    out = aero.piece_loads(
        v * math.cos(a), 0.0, v * math.sin(a), 0, 0, 0, plain, z, z, z[None], RHO
    )
    assert abs(out[4]) < 1e-15  # the strips' moment cancels to rounding
