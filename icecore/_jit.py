"""The one place that decides how kernels are compiled.

Every ``@njit`` in icecore goes through :func:`jit` so that caching, the error model
and threading are set once.  Environment overrides (read at import time):

``ICECORE_JIT_CACHE``   "0" disables the on-disk cache (default "1").
``ICECORE_FASTMATH``    "1" enables fastmath (default "0": no benchmark has shown it safe
                        for the atan2/log terms near panel edges).
``NUMBA_THREADING_LAYER`` defaults to "omp": it tolerates several Python threads calling a
                        parallel kernel at once (several Streamlit sessions), where the
                        ``workqueue`` fallback aborts the process.
``NUMBA_CACHE_DIR``     defaults to ``~/.cache/icecore/numba/<hash>``, the hash taken over
                        every kernel module (``*/kernels/*.py``) and this file.  Numba
                        checks only the source file of the function it loads from its
                        cache, so a trajectory kernel that inlines a field kernel from
                        another file would otherwise keep running stale code after that
                        file changed.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

os.environ.setdefault("NUMBA_THREADING_LAYER", "omp")


def _kernel_hash() -> str:
    root = Path(__file__).resolve().parent
    h = hashlib.sha256()
    for f in [*sorted(root.glob("*/kernels/*.py")), Path(__file__).resolve()]:
        h.update(f.read_bytes())
    return h.hexdigest()[:16]


if "NUMBA_CACHE_DIR" not in os.environ:
    _cache_root = (
        Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "icecore" / "numba"
    )
    os.environ["NUMBA_CACHE_DIR"] = str(_cache_root / _kernel_hash())

import numba  # noqa: E402
import numba.core.cgutils  # noqa: E402
import numba.extending  # noqa: E402

# numba may have been imported (and read its config) before us
numba.config.CACHE_DIR = os.environ["NUMBA_CACHE_DIR"]

CACHE = os.environ.get("ICECORE_JIT_CACHE", "1") != "0"
FASTMATH = os.environ.get("ICECORE_FASTMATH", "0") == "1"


def jit(*args, parallel: bool = False, refcount: bool = True, **kwargs):
    """``numba.njit`` with the house settings (``cache``, ``error_model="numpy"``).

    ``refcount=False`` compiles without numba's reference counting (``_nrt=False``): for the
    kernels a flight runs at every step (the integrator, the plate's loads, the field
    evaluation, the event tests), which take arrays but neither allocate nor keep one, and
    whose callees are compiled the same way.  Numba otherwise calls ``NRT_incref`` and
    ``NRT_decref`` for every array it passes or views and cannot prove short-lived, even on
    borrowed arrays (:func:`borrowed`, a null count): 14 % of a flight's samples in
    ``perf`` (``bench/perf_flight.py``), and the loads of the field tuple's 62 counts
    around them; without them the default 500 pieces fly 22-24 % faster."""
    options = dict(cache=CACHE, error_model="numpy", fastmath=FASTMATH, parallel=parallel)
    if not refcount:
        options["_nrt"] = False
    options.update(kwargs)
    if args and callable(args[0]):
        return numba.njit(**options)(args[0])
    return numba.njit(*args, **options)


prange = numba.prange


def set_threads(n: int | None) -> int:
    """Set the number of kernel threads (``None``: all cores); returns the number in use."""
    if n is not None:
        numba.set_num_threads(max(1, min(int(n), numba.config.NUMBA_NUM_THREADS)))
    return numba.get_num_threads()


def _detach(context, builder, ty, value):
    if isinstance(ty, numba.types.Array):
        ary = context.make_array(ty)(context, builder, value=value)
        ary.meminfo = numba.core.cgutils.get_null_value(ary.meminfo.type)
        ary.parent = numba.core.cgutils.get_null_value(ary.parent.type)
        return ary._getvalue()
    out = value
    for i, t in enumerate(ty):
        out = builder.insert_value(
            out, _detach(context, builder, t, builder.extract_value(value, i)), i
        )
    return out


def _arrays(ty) -> bool:
    if isinstance(ty, numba.types.Array):
        return True
    return isinstance(ty, numba.types.BaseTuple) and all(_arrays(t) for t in ty)


@numba.extending.intrinsic
def borrowed(typingctx, arrays):
    """An array, or a (nested) tuple of arrays, viewed without its reference count: the
    same data, shape and strides, no owner.

    Numba increments and decrements the count of every array argument on entering and
    leaving each function that is not inlined.  The field tuple holds 63 arrays and a
    flight's field evaluation passes it down three functions deep, so every evaluation
    paid some 380 atomic updates, on counts that the threads flying other pieces update
    too (the cache lines bounce between cores): measured, 2 us of a 2.3 us grid lookup.
    A borrowed view's count is null and those updates are skipped.  It is only valid
    while the arrays it came from are alive, so borrow inside the kernel that holds them
    and never return or keep the view."""
    if not _arrays(arrays):
        return None

    def codegen(context, builder, signature, args):
        return _detach(context, builder, arrays, args[0])

    return arrays(arrays), codegen
