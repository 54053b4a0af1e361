"""The footprint of the default mesh is converged: a coarser mesh of the same family gives
the same statistics within their standard errors, the thesis's 18 x 5 mesh does not
(docs/physics.md section 3, "Near-surface velocity"; the N = 4,000 study is
bench/footprint_convergence.py)."""

import numpy as np
import pytest

from icecore.montecarlo.runner import run_study
from icecore.specs import StudySpec, WingSpec

N = 300


def _summary(fp):
    c = fp[fp["outcome"] == "crossed"]
    n, k = len(fp), len(c)
    p = k / n
    return {
        "crossed": (p, np.sqrt(p * (1 - p) / n)),
        "mean_z": (c["z"].mean(), c["z"].std(ddof=1) / np.sqrt(k)),
        "std_z": (c["z"].std(ddof=1), c["z"].std(ddof=1) / np.sqrt(2 * (k - 1))),
        "mean_y": (c["y"].mean(), c["y"].std(ddof=1) / np.sqrt(k)),
    }


@pytest.fixture(scope="module")
def footprints():
    base = StudySpec(n_trajectories=N, seed=5)  # the same pieces on every mesh
    return {
        name: run_study(base.replace(wing=w)).footprints
        for name, w in (
            ("default", base.wing),
            ("coarser", WingSpec(n_chord=64)),
            ("thesis", WingSpec.thesis_mesh()),
        )
    }


def test_two_resolutions_agree_within_standard_errors(footprints):
    ref, other = _summary(footprints["default"]), _summary(footprints["coarser"])
    for key, (v, se) in ref.items():
        assert abs(other[key][0] - v) < se, (key, v, other[key][0], se)
    # piece by piece: the same outcome for all but a few (measured at N = 400, seed 5: all)
    assert np.mean(footprints["coarser"]["outcome"] != footprints["default"]["outcome"]) < 0.02


def test_thesis_mesh_moves_the_footprint(footprints):
    # the 18 x 5 field next to the nose is off by tens of per cent of U: the same pieces
    # end differently (measured at N = 400, seed 5: 5.5 %; strikes fall from 58 % to 52 %)
    assert np.mean(footprints["thesis"]["outcome"] != footprints["default"]["outcome"]) > 0.03
