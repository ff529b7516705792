"""Byte-identical outputs of two checkouts: `fastrail paper --json`, `fastrail compare --json` and a
small sweep, run from each checkout's sources, compared file by file.

    python bench/compare_outputs.py OTHER_CHECKOUT [--quick]

OTHER_CHECKOUT is a directory with `src/fastrail` (e.g. `git worktree add ../base <ref>`). The
timing columns of the text output are not compared (the JSON files hold no timings).
"""

import argparse
import filecmp
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]
SPEC = """description = "output identity check"
vehicle = "vt642"
track = "maintalbahn"
optimise_braking = false

[grid]
reserve = [0.05, 0.10]
"vehicle.mass_kg" = [80000.0, 88000.0]
"""
DUMP = """import json, sys
import numpy as np
import fastrail
r = fastrail.read_sweep(sys.argv[1])
print(json.dumps({n: np.asarray(r[n]).tolist() for n in r.dtype.names}, sort_keys=True))
"""


def run(checkout, out, quick):
    env = dict(os.environ, PYTHONPATH=str(Path(checkout) / "src"))
    cli = [sys.executable, "-c", "import sys; from fastrail.cli import main; sys.exit(main())"]
    paper = ["paper", "--json", str(out / "paper.json")] + (["--no-reference"] if quick else [])
    jobs = [paper, ["compare", "--json", str(out / "compare.json")],
            ["sweep", str(out / "spec.toml"), "--store", str(out / "sweep.h5"), "--quiet"]]
    (out / "spec.toml").write_text(SPEC)
    for args in jobs:
        subprocess.run(cli + args, env=env, check=True, capture_output=True, text=True)
    dump = subprocess.run([sys.executable, "-c", DUMP, str(out / "sweep.h5")], env=env, check=True,
                          capture_output=True, text=True)
    (out / "sweep.json").write_text(dump.stdout)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("other", help="the other checkout (a directory holding src/fastrail)")
    ap.add_argument("--quick", action="store_true", help="paper without the DP reference")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        a, b = Path(tmp, "this"), Path(tmp, "other")
        a.mkdir(), b.mkdir()
        run(HERE, a, args.quick)
        run(args.other, b, args.quick)
        same = {name: filecmp.cmp(a / name, b / name, shallow=False)
                for name in ("paper.json", "compare.json", "sweep.json")}
    print(json.dumps(same, indent=1))
    return 0 if all(same.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
