"""The fast field's kernel tuple is read and built by name (icecore.flow.kernels.field_layout):
the slots are 0 .. N_SLOTS-1 once each, ``FastField.flat_args`` puts each array in its
named slot, and no kernel reads the tuple by a bare number."""

import re
from pathlib import Path

import numpy as np

import icecore as ic
from icecore.flow.fastfield import exact_field
from icecore.flow.kernels import field_layout as slot

ROOT = Path(__file__).resolve().parents[2] / "icecore"


def test_slots_are_numbered_once_each_in_order():
    assert len(slot.SLOTS) == slot.N_SLOTS
    assert [getattr(slot, name) for name in slot.SLOTS] == list(range(slot.N_SLOTS))


def test_no_kernel_reads_the_field_tuple_by_number():
    bare = re.compile(r"\bfield\[\s*\d")
    hits = [
        f"{path.relative_to(ROOT)}:{n}"
        for path in ROOT.rglob("*.py")
        for n, line in enumerate(path.read_text().splitlines(), 1)
        if bare.search(line)
    ]
    assert not hits


def test_flat_args_puts_each_array_in_its_named_slot():
    sol = ic.solve_flow(ic.WingSpec.thesis_mesh())
    ff = exact_field(sol)
    args = ff.flat_args()
    assert len(args) == slot.N_SLOTS
    assert all(isinstance(a, np.ndarray) for a in args)
    assert args[slot.QINF] is ff.qinf
    assert args[slot.BODY_VERTS] is ff.clusters.verts
    assert args[slot.BODY_SSRC] is ff.clusters.ssrc
    assert args[slot.BODY_E_OFF] is ff.e_off and args[slot.BODY_S_OFF] is ff.s_off
    assert args[slot.WAKE_VERTS] is ff.wake.verts and args[slot.WAKE_QINF] is ff.wake.qinf
    assert args[slot.V_LIST] is ff.v_list and args[slot.V_OFF] is ff.v_off
    assert args[slot.GRID_VALUES] is ff.grid.values and args[slot.GRID_FLAGS] is ff.grid.flags
    assert args[slot.CLUSTER_LEVELS].tolist() == [ff.cluster_levels]
    assert args[slot.REST_GROUP].tolist() == [-1, 0, 0]
    assert args[slot.GRID_WAKE].shape == (0, 3) and args[slot.FRAMES].shape == (0, 4, 3)
    assert args[slot.MACH_MAP] is ff.mach
