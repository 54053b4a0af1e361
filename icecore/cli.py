"""The ``icecore`` command: ``validate | run | reproduce | sweep | bench``."""
from __future__ import annotations

import argparse
import sys
import time


def _validate(args: argparse.Namespace) -> int:
    from icecore.validation import format_table, run_all

    t0 = time.perf_counter()
    print("icecore validate: flow solver against independent references" + (" (quick)" if args.quick else ""), flush=True)
    rows = run_all(quick=args.quick)
    print(format_table(rows))
    print(f"\n{len(rows)} comparisons in {time.perf_counter() - t0:.1f} s")
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="icecore", description="Ice-shedding trajectories and footprint maps.")
    sub = p.add_subparsers(dest="command", required=True)
    v = sub.add_parser("validate", help="compare the flow solver with independent references, print a table")
    v.add_argument("--quick", action="store_true", help="test-suite mesh sizes (seconds instead of a minute)")
    v.set_defaults(func=_validate)
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except ValueError as exc:  # SpecError and friends: a clear message, no traceback
        print(f"icecore: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("icecore: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
