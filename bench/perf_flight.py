"""Where a flight's time goes, by jitted function: the default pieces under Linux ``perf``.

    python bench/perf_flight.py [--n 200] [--repeat 6] [--out /tmp/flight.perf] [--jet Y]
    perf report -i /tmp/flight.perf --no-children --sort sym --stdio

``perf`` cannot name numba's functions by itself: their code is generated in memory.  This
script compiles the kernels afresh (a new ``NUMBA_CACHE_DIR``: functions loaded from the
cache carry no LLVM module to take their names from, which costs a few minutes of
compilation), writes the address of every compiled function to ``/tmp/perf-<pid>.map``
(the file ``perf report`` reads for code generated at run time), then records the flights
alone, one thread, with ``perf record -p``.  ``--jet Y`` flies the pieces of
``AircraftSpec.aft_engine_jet()`` shed at span station Y (m), plane at the fan faces, in
place of the default wing's.  A function's size in the map is the distance
to the next one, so a few per cent of samples can land on the wrong neighbour.  The map
stays in ``/tmp`` for ``perf report``.

Measured on the default 200 pieces (December 2026; the note of issue 19): the strike
test's inside test took some 14 % of a flight, and the refcount calls ``NRT_incref`` and
``NRT_decref`` 14 % even on borrowed arrays (both since removed: the nearest face first,
and the step's kernels compiled without reference counts).
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import tempfile
import time

if __name__ == "__main__":
    # before numba is imported: the kernels are compiled here, not loaded from a cache
    os.environ["NUMBA_CACHE_DIR"] = tempfile.mkdtemp(prefix="icecore-perf-")

import numba  # noqa: E402
from _probe import probed  # noqa: E402

import icecore as ic  # noqa: E402
from icecore.montecarlo.runner import flow_for, fly_pieces  # noqa: E402
from icecore.montecarlo.sampling import field_region  # noqa: E402


def _symbols() -> list[tuple[int, str]]:
    """(address, name) of every function compiled in this process."""
    import gc

    out, seen = set(), set()
    for obj in gc.get_objects():
        if not isinstance(obj, numba.core.registry.CPUDispatcher):
            continue
        for cres in obj.overloads.values():
            lib = cres.library
            if id(lib) in seen or lib._final_module is None:
                continue
            seen.add(id(lib))
            engine = lib._codegen._engine
            for fn in lib._final_module.functions:
                if fn.is_declaration:
                    continue
                addr = engine.get_function_address(fn.name)
                if addr:
                    out.add((addr, fn.name))
    return sorted(out)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=200)
    ap.add_argument("--repeat", type=int, default=6)
    ap.add_argument("--out", default="/tmp/flight.perf")
    ap.add_argument("--jet", type=float, default=None)
    args = ap.parse_args()
    numba.set_num_threads(1)
    if args.jet is None:
        spec = ic.StudySpec(n_trajectories=args.n)
    else:
        ac = ic.AircraftSpec.aft_engine_jet()
        plane_x = round(max(c.position[0] + c.fan_depth for c in ac.nacelles), 3)
        spec = ic.StudySpec(
            aircraft=ac, plane_x=plane_x, n_trajectories=args.n, shed=ic.ShedSpec(span_y=args.jet)
        )
    flow = flow_for(spec)
    flow.fast_field(spec.plane_x, **field_region(spec))
    fly_pieces(spec, 0, args.n, flow)  # compiles every kernel the flight uses
    syms = _symbols()
    with open(f"/tmp/perf-{os.getpid()}.map", "w") as f:
        for k, (addr, name) in enumerate(syms):
            size = syms[k + 1][0] - addr if k + 1 < len(syms) else 4096
            f.write(f"{addr:x} {min(size, 1 << 20):x} {name}\n")
    rec = subprocess.Popen(
        ["perf", "record", "-F", "4000", "-o", args.out, "-p", str(os.getpid())],
        stderr=subprocess.DEVNULL,
    )
    time.sleep(1.0)
    t = time.perf_counter()
    for _ in range(args.repeat):
        fly_pieces(spec, 0, args.n, flow)
    wall = time.perf_counter() - t
    rec.send_signal(signal.SIGINT)
    rec.wait()
    print(f"{len(syms)} functions mapped; {args.repeat} x {args.n} pieces in {wall:.2f} s")
    print(f"perf report -i {args.out} --no-children --sort sym --stdio", file=sys.stderr)


if __name__ == "__main__":
    with probed():
        main()
