"""Regenerate the golden values of every shipped config (review the output before committing).

    .venv/bin/python tests/golden/regenerate.py          # rewrite tests/golden/*.json
    .venv/bin/python tests/golden/regenerate.py --check  # compare only, write nothing
    .venv/bin/python tests/golden/regenerate.py ufu_amb_rig   # only the configs named

For each config, prints every golden quantity's change against the stored file, relative
to the quantity's scale, beside the tolerance tests/test_configs.py allows
(tests/golden_values.py); "MOVED" marks a change beyond it, "NOT IN BOTH" a quantity
only one of the two has (or of another shape). A change within tolerance is
rounding (another BLAS kernel, thread count or solver path); a text diff of the JSON
shows such noise in every small entry, so judge a regeneration by this output. With
--check, the exit code is 1 when anything moved.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
CONFIGS = HERE.parents[1] / "configs"
sys.path.insert(0, str(HERE.parent))             # tests/: golden_values, tolerances

from golden_values import compare, golden  # noqa: E402


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true",
                        help="compare with the stored files only; write nothing")
    parser.add_argument("names", nargs="*", metavar="CONFIG",
                        help="config names (file stems) to regenerate; default: all")
    args = parser.parse_args()
    from ambctl.config import load
    from ambctl.pipeline import run

    moved = False
    paths = sorted(CONFIGS.glob("*.yaml"))
    unknown = set(args.names) - {p.stem for p in paths}
    if unknown:
        parser.error(f"no such config in {CONFIGS}: {', '.join(sorted(unknown))}")
    for path in paths:
        if args.names and path.stem not in args.names:
            continue
        target = HERE / f"{path.stem}.json"
        new = golden(run(load(path), until="simulate"))
        print(path.stem)
        if target.exists():
            for name, dev, tol in compare(new, json.loads(target.read_text())):
                flag = "" if dev <= tol else (
                    "   MOVED" if dev < float("inf") else "   NOT IN BOTH (or reshaped)")
                moved |= bool(flag)
                print(f"  {name:40s} {dev:9.2e}  (tolerance {tol:.1e}){flag}")
        else:
            print("  (new file)")
        if not args.check:
            target.write_text(json.dumps(new, indent=1) + "\n")
            print(f"  wrote {target}")
    return 1 if (args.check and moved) else 0


if __name__ == "__main__":
    sys.exit(main())
