"""Spec validation messages and exact TOML round-trips."""

import pytest

from icecore.specs import (
    FlowSpec,
    InletSpec,
    PlateSpec,
    SpecError,
    StudySpec,
    WingSpec,
    dumps_toml,
    load_toml,
    loads_toml,
    save_toml,
)


def test_defaults_are_table32():
    s = StudySpec()
    assert (s.wing.span, s.wing.root_chord) == (5.0, 1.0)
    # the converged mesh by default; the thesis's 18 x 5 panelling stays one call away
    assert (s.wing.n_chord, s.wing.n_span, s.wing.chord_spacing) == (112, 6, "nose")
    t = WingSpec.thesis_mesh()
    assert (t.n_chord, t.n_span, t.chord_spacing, t.span_spacing) == (18, 5, "cosine", "uniform")
    assert (s.flow.speed, s.flow.density, s.flow.gravity) == (113.0, 0.77, 9.671)
    assert (s.plate.length, s.plate.width, s.plate.thickness, s.plate.mass_kg) == (
        0.2122,
        0.1061,
        0.002,
        0.0076,
    )
    assert (s.shed.span_y, s.shed.offset, s.plane_x) == (3.0, 0.01, 6.5)


def test_toml_round_trip_exact(tmp_path):
    spec = StudySpec(
        wing=WingSpec.thesis_mesh(sweep_deg=12.345678901234567, mirror=True, span=4.0),
        flow=FlowSpec(aoa_deg=0.1 + 0.2),
        plate=PlateSpec(density=917.0),
        inlet=InletSpec(y=2.5, z=0.3, radius=0.7),
        seed=2**40 + 3,
        n_trajectories=1234,
        shed={"span_y": 1.5},
    )
    path = tmp_path / "s.toml"
    save_toml(spec, path)
    back = load_toml(path)
    assert back == spec
    assert back.flow.aoa_deg == 0.1 + 0.2  # bitwise
    assert loads_toml(dumps_toml(spec.wing)) == spec.wing


@pytest.mark.parametrize(
    "kwargs, words",
    [
        ({"shed": {"span_y": 7.0}}, "shed.span_y"),
        ({"plane_x": -1.0}, "plane_x"),
        ({"n_trajectories": 0}, "n_trajectories"),
        ({"n_trajectories": 10**9}, "n_trajectories"),
        ({"flow": {"speed": -3}}, "FlowSpec.speed"),
        ({"plate": {"width": 0.5}}, "PlateSpec.width"),
        ({"wing": {"bogus": 1}}, "not a known field"),
    ],
)
def test_errors_name_field_and_range(kwargs, words):
    with pytest.raises(SpecError) as err:
        StudySpec(**kwargs)
    assert words in str(err.value)
    assert "Traceback" not in str(err.value)


def test_plate_mass_or_density():
    with pytest.raises(SpecError, match="not both"):
        PlateSpec(mass=0.01, density=900.0)
    assert PlateSpec(density=917.0).mass_kg == pytest.approx(917.0 * 0.2122 * 0.1061 * 0.002)


def test_bad_toml_text():
    with pytest.raises(SpecError, match="not valid TOML"):
        loads_toml("[StudySpec\nx=")
    with pytest.raises(SpecError, match="exactly one table"):
        loads_toml("[Foo]\na = 1\n")
    with pytest.raises(SpecError, match="StudySpec.n_trajectories"):
        loads_toml("[StudySpec]\nn_trajectories = -5\n")


def test_an_aircraft_behind_the_default_plane_collects_at_its_fan_face():
    """aft_engine_jet's wing root is at x = 7.8 m, behind the thesis's plane x = 6.5 m: a
    plane left at its default goes to the aftmost fan face (highlight x + fan depth); a
    plane the user gives is checked, never moved."""
    from icecore.specs import AircraftSpec

    jet = AircraftSpec.aft_engine_jet()
    face = max(n.position[0] + n.fan_depth for n in jet.nacelles)
    spec = StudySpec(aircraft=jet)
    assert spec.plane_x == face > 7.8
    assert loads_toml(dumps_toml(spec)) == spec and spec.replace(seed=2).plane_x == face
    with pytest.raises(SpecError, match=r"plane_x = 6.5: must be downstream .* fan face"):
        StudySpec(aircraft=jet, plane_x=6.5)
    # where the default plane is downstream of the shed point it stays
    assert StudySpec(aircraft=AircraftSpec.small_wing_body()).plane_x == 6.5
    assert StudySpec().plane_x == 6.5
