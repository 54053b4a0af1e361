"""Saved study folders that are damaged or hostile: ``load_study`` reads them back exactly
or raises a clean ``ValueError`` naming the file (SpecError / StoreError) -- and never
executes or unpickles anything."""

import json
import os
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from hypothesis import given
from hypothesis import strategies as st
from icecore_strategies import FAST, message_ok

from icecore.montecarlo.runner import load_study, run_study
from icecore.specs import StudySpec, WingSpec, dumps_toml

SPEC = StudySpec(
    wing=WingSpec.thesis_mesh(), n_trajectories=12, dt=1e-3, seed=9, velocity_model="exact"
)


@pytest.fixture(scope="module")
def good(tmp_path_factory):
    path = tmp_path_factory.mktemp("study") / "good"
    res = run_study(SPEC)
    res.save(path)
    meta = json.loads((path / "meta.json").read_text())
    meta["timings"] = {}  # fixed bytes: the examples below do not depend on run times
    (path / "meta.json").write_text(json.dumps(meta, indent=1))
    return path, res


def variant(
    good_path: Path, tmp: Path, meta: bytes | None = None, parquet: bytes | None = None, table=None
) -> Path:
    d = tmp / f"v{len(list(tmp.iterdir()))}"
    shutil.copytree(good_path, d)
    if meta is not None:
        (d / "meta.json").write_bytes(meta)
    if parquet is not None:
        (d / "footprints.parquet").write_bytes(parquet)
    if table is not None:
        pq.write_table(table, d / "footprints.parquet")
    return d


def load_clean(d: Path):
    """load_study either works or raises a ValueError with a one-line message."""
    try:
        return load_study(d)
    except ValueError as exc:
        message_ok(exc)
        return None


def test_round_trip_is_exact(good):
    path, res = good
    back = load_study(path)
    assert back.spec == SPEC
    pd.testing.assert_frame_equal(back.footprints, res.footprints, check_exact=True)


@FAST
@given(st.binary(max_size=200))
def test_meta_json_replaced_by_random_bytes(good, tmp_path_factory, data):
    """Garbage meta.json is refused, naming the file (a loader that accepted it fails here)."""
    with pytest.raises(ValueError) as err:
        load_study(variant(good[0], tmp_path_factory.mktemp("m"), meta=data))
    message_ok(err.value)
    assert "meta.json" in str(err.value)


@FAST
@given(st.data())
def test_spec_inside_meta_json_corrupted(good, tmp_path_factory, data):
    """Bytes of the spec's TOML flipped, dropped or inserted (the JSON stays valid)."""
    meta = json.loads((good[0] / "meta.json").read_text())
    toml = bytearray(meta["spec_toml"].encode())
    for _ in range(data.draw(st.integers(1, 4))):
        k = data.draw(st.integers(0, len(toml) - 1))
        op = data.draw(st.sampled_from(["flip", "drop", "insert"]))
        if op == "flip":
            toml[k] ^= 1 << data.draw(st.integers(0, 6))
        elif op == "drop":
            del toml[k]
        else:
            toml[k:k] = data.draw(
                st.sampled_from(
                    [b"[", b"]", b"=", b"\n", b'"', b"nan", b"-", b"9" * 30, b"\n[StudySpec]\n"]
                )
            )
    meta["spec_toml"] = toml.decode("utf-8", "replace")
    res = load_clean(variant(good[0], tmp_path_factory.mktemp("t"), meta=json.dumps(meta).encode()))
    if res is not None:
        assert isinstance(res.spec, StudySpec)


@FAST
@given(st.data())
def test_parquet_truncated(good, tmp_path_factory, data):
    raw = (good[0] / "footprints.parquet").read_bytes()
    cut = data.draw(st.integers(0, len(raw) - 1))
    d = variant(good[0], tmp_path_factory.mktemp("p"), parquet=raw[:cut])
    with pytest.raises(ValueError) as err:
        load_study(d)
    message_ok(err.value)
    assert "footprints.parquet" in str(err.value)


def test_pickled_extension_type_is_never_unpickled(good, tmp_path):
    """A parquet column claiming the legacy pickle-based Arrow extension type (the
    pyarrow CVE-2023-47248 vector) whose payload would create a file when unpickled."""
    marker = tmp_path / "PWNED"

    class Evil:
        def __reduce__(self):
            return (os.system, (f"touch {marker}",))

    import pickle

    table = pq.read_table(good[0] / "footprints.parquet")
    i = table.schema.get_field_index("y")
    field = table.schema.field(i).with_metadata(
        {
            b"ARROW:extension:name": b"arrow.py_extension_type",
            b"ARROW:extension:metadata": pickle.dumps(Evil()),
        }
    )
    hostile = table.cast(table.schema.set(i, field))
    d = variant(good[0], tmp_path, table=hostile)
    load_clean(d)
    assert not marker.exists()


def test_toml_spec_is_data_not_code(good, tmp_path):
    """Strings that would mean something to a shell, Python or a template stay strings."""
    evil = SPEC.replace(
        wing={
            **SPEC.wing.model_dump(),
            "airfoil": "NACA0012'; import os; os.system('touch PWNED') #",
        }
    )
    meta = json.loads((good[0] / "meta.json").read_text())
    meta["spec_toml"] = dumps_toml(evil)
    res = load_study(variant(good[0], tmp_path, meta=json.dumps(meta).encode()))
    assert res.spec.wing.airfoil.startswith("NACA0012'") and not (tmp_path / "PWNED").exists()


def test_missing_files(good, tmp_path):
    with pytest.raises((FileNotFoundError, ValueError), match="meta.json"):
        load_study(tmp_path / "nowhere")
    d = variant(good[0], tmp_path)
    (d / "footprints.parquet").unlink()
    with pytest.raises((FileNotFoundError, ValueError), match="footprints.parquet"):
        load_study(d)


# ------------------------------------------------------------ damaged folders, one by one
def _meta_with(good_path, **changes):
    meta = json.loads((good_path / "meta.json").read_text())
    for k, v in changes.items():
        if v is KeyError:
            meta.pop(k)
        else:
            meta[k] = v
    return json.dumps(meta).encode()


@pytest.mark.parametrize(
    "changes",
    [
        {"spec_toml": KeyError},
        {"spec_toml": None},
        {"spec_toml": 7},
        {"timings": [1, 2, 3]},
        {"timings": "abc"},
    ],
    ids=["no-spec", "spec-null", "spec-number", "timings-list", "timings-str"],
)
def test_meta_json_field_types(good, tmp_path, changes):
    with pytest.raises(ValueError, match="meta.json") as err:
        load_study(variant(good[0], tmp_path, meta=_meta_with(good[0], **changes)))
    message_ok(err.value)


def test_meta_json_deeply_nested(good, tmp_path):
    with pytest.raises(ValueError, match="meta.json"):
        load_study(variant(good[0], tmp_path, meta=b"[" * 100_000 + b"]" * 100_000))


@pytest.mark.parametrize("damage", ["footer", "pandas-meta-type", "pandas-meta-json"])
def test_damaged_parquet_gives_clean_error(good, tmp_path, damage):
    raw = (good[0] / "footprints.parquet").read_bytes()
    if damage == "footer":
        n = int.from_bytes(raw[-8:-4], "little")
        d = variant(good[0], tmp_path, parquet=raw[: -8 - n] + b"\xff" * n + raw[-8:])
    else:
        t = pq.read_table(good[0] / "footprints.parquet")
        md = json.loads(t.schema.metadata[b"pandas"])
        bad = (
            json.dumps({**md, "columns": 5}).encode()
            if damage == "pandas-meta-type"
            else b"{not json"
        )
        d = variant(
            good[0],
            tmp_path,
            table=t.replace_schema_metadata({**t.schema.metadata, b"pandas": bad}),
        )
    with pytest.raises(ValueError, match="footprints.parquet") as err:
        load_study(d)
    message_ok(err.value)


@pytest.mark.parametrize("edit", ["outcome", "nan", "text", "pieces", "rows"])
def test_inconsistent_tables_are_refused(good, tmp_path, edit):
    f = good[1].footprints.copy()
    if edit == "outcome":
        f["outcome"] = "bogus"
    elif edit == "nan":
        f.loc[0, "y"] = np.nan
    elif edit == "text":
        f["z"] = "1.0"
    elif edit == "pieces":
        f["piece"] = f["piece"].to_numpy()[::-1]
    else:
        f = f.iloc[:5]
    d = variant(good[0], tmp_path, table=pa.Table.from_pandas(f, preserve_index=False))
    with pytest.raises(ValueError, match="footprints.parquet") as err:
        load_study(d)
    message_ok(err.value)


@pytest.mark.parametrize("damage", ["run.json", "chunk"])
def test_in_process_resume_checks_its_folder(tmp_path, damage):
    import threading

    d = tmp_path / "run"
    ev = threading.Event()
    run_study(
        SPEC,
        chunk_size=4,
        results_dir=d,
        cancel=ev,
        progress=lambda done, n: ev.set() if done >= 8 else None,
    )
    if damage == "run.json":
        (d / "run.json").write_text("")
        with pytest.raises(ValueError, match="run.json"):
            run_study(SPEC, results_dir=d, resume=True)
    else:
        a, b = sorted((d / "chunks").glob("chunk-*.parquet"))
        b.write_bytes(a.read_bytes())  # the second chunk now holds the first one's pieces
        with pytest.raises(ValueError, match="chunk-0000000004"):
            run_study(SPEC, results_dir=d, resume=True)
