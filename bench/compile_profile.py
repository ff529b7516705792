"""What a first run compiles, and for how long: a CLI command in a fresh process on an empty JIT cache,
with Numba's compile events recorded.

    python bench/compile_profile.py [--ref /path/to/other/checkout] [--json F] [-- paper --no-reference]

Prints the command's wall and CPU time and every kernel specialisation compiled that took at least
0.5 s, indented under the kernel whose compile triggered it (times include the nested compiles). The
listing covers the command's own process: a first ``fastrail paper`` compiles in two worker processes
(``studies.paper_runs``), so its listing is empty; ``-- paper --no-reference --jobs 1`` lists them. The
CPU time is the whole process tree's, workers included.
With ``--ref`` the other checkout runs the same command right after, on its own empty cache, and
the two totals are printed side by side (one run each: a cold compile takes minutes, so pair it
with ``bench_interface.py`` for repeated figures).
"""

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent.parent

# runs inside the fresh process: the command under a listener of Numba's "numba:compile" events
_PROFILED = r"""
import json, os, resource, sys, time
from numba.core import event

class Compiles(event.Listener):
    def __init__(self):
        self.open, self.rows = [], []
    def on_start(self, ev):
        self.open.append(time.perf_counter())
    def on_end(self, ev):
        t0 = self.open.pop()
        data = ev.data or {}
        fn = getattr(data.get("dispatcher"), "py_func", None)
        name = f"{fn.__module__}.{fn.__qualname__}" if fn is not None else "?"
        args = str(data.get("args", ""))
        self.rows.append([len(self.open), name, args[:60], time.perf_counter() - t0])

listener = Compiles()
event.register("numba:compile", listener)
t0 = time.perf_counter()
from fastrail.cli.main import main
with open(os.devnull, "w") as quiet:
    sys.stdout = quiet
    rc = main(sys.argv[1:])
    sys.stdout = sys.__stdout__
usage = resource.getrusage(resource.RUSAGE_SELF)
print(json.dumps({"rc": rc, "wall_s": time.perf_counter() - t0, "cpu_s": usage.ru_utime + usage.ru_stime,
                  "compiles": listener.rows}))
"""


def profile(tree, command):
    """The figures of ``command`` (CLI arguments) run on checkout ``tree`` with an empty JIT cache."""
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, PYTHONPATH=str(Path(tree) / "src"), NUMBA_CACHE_DIR=cache)
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        out = subprocess.run([sys.executable, "-c", _PROFILED, *command], env=env, capture_output=True,
                             text=True, check=True, cwd=tempfile.gettempdir())
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
    fig = json.loads(out.stdout.strip().splitlines()[-1])
    # the process's own getrusage misses its workers; the children's account here holds the whole tree
    fig["cpu_s"] = (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)
    return fig


def report(label, fig, min_s=0.5):
    print(f"{label}: wall {fig['wall_s']:.1f} s, CPU {fig['cpu_s']:.1f} s, exit {fig['rc']}; "
          f"{len(fig['compiles'])} specialisations compiled")
    # the events end callee first: reversed, each kernel comes above the compiles it triggered
    for depth, name, args, sec in reversed(fig["compiles"]):
        if sec >= min_s:
            print(f"  {'  ' * depth}{sec:6.1f} s  {name.replace('fastrail.kernels.', '')}  {args[:40]}")


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    command = ["paper", "--no-reference"]
    if "--" in argv:
        i = argv.index("--")
        argv, command = argv[:i], argv[i + 1:]
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ref", help="another checkout to run the same command on, right after")
    ap.add_argument("--new", default=str(HERE), help="this checkout (default: the one holding this script)")
    ap.add_argument("--json", help="also write the figures to this JSON file")
    args = ap.parse_args(argv)
    figures = {"command": command, "new": profile(args.new, command)}
    report(f"new ({args.new})", figures["new"])
    if args.ref:
        figures["ref"] = profile(args.ref, command)
        report(f"ref ({args.ref})", figures["ref"])
        print(f"wall new / ref: {figures['new']['wall_s'] / figures['ref']['wall_s']:.3f}; "
              f"CPU {figures['new']['cpu_s'] / figures['ref']['cpu_s']:.3f}")
    if args.json:
        Path(args.json).write_text(json.dumps(figures, indent=1))


if __name__ == "__main__":
    main()
