"""Which CPU pin decides the bits? A short real GEM run (the smoke preset, 2 epochs, 60 actions,
8 gradient steps: GEM's projection fires) under the pins, then under each variant below, each
result file compared with the pinned one field by field (``same_results.differences``).

    python benchmarks/pins.py [--out /tmp/pins-measure] [--only NAME ...]

The variants run with ``LLFTC_BENCH_NO_PINS=1`` and the pin variables set by hand: ``all by
hand`` sets every pin (it must equal the pinned run), each ``without X`` leaves one variable
unset (the library's own choice on this machine), ``X=v`` sets another value, ``without the
thread pins`` leaves every pool at one thread per core, and ``nothing pinned`` sets nothing (this
machine's defaults). The host's own values of the variables are removed
first. Prints, per variant, the number of differences and the first one.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from same_results import differences  # noqa: E402

from llftc_bench import pins  # noqa: E402

#: the run: short, and GEM projects at least once (method_stats.projections > 0)
FLAGS = ["--method", "gem", "--config", "configs/smoke.yaml", "--epochs", "2", "--env.max-actions", "60",
         "--policy.steps", "8", "--wandb", "disabled", "--overwrite"]
ALL = {**pins.ISA_PINS, **pins.THREAD_PINS}


def variants() -> dict[str, dict[str, str] | None]:
    """Name -> the variables set by hand (None: the pins on)."""
    out: dict[str, dict[str, str] | None] = {"pinned": None, "all by hand": dict(ALL)}
    for k in pins.ISA_PINS:
        out[f"without {k}"] = {n: v for n, v in ALL.items() if n != k}
    out["ATEN_CPU_CAPABILITY=default"] = {**ALL, "ATEN_CPU_CAPABILITY": "default"}
    out["MKL_CBWR=COMPATIBLE"] = {**ALL, "MKL_CBWR": "COMPATIBLE"}
    # the thread variables stand in for each other (OpenBLAS reads OMP_NUM_THREADS without its own),
    # so each pool is set to 2 on its own instead of left out
    out["OPENBLAS_NUM_THREADS=2"] = {**ALL, "OPENBLAS_NUM_THREADS": "2"}
    out["OMP_NUM_THREADS=2 MKL_NUM_THREADS=2"] = {**ALL, "OMP_NUM_THREADS": "2", "MKL_NUM_THREADS": "2"}
    out["without the thread pins"] = dict(pins.ISA_PINS)
    out["nothing pinned"] = {}
    return out


def run(out: Path, name: str, by_hand: dict[str, str] | None) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in ALL and k != pins.OFF}
    env["PYTHONPATH"] = os.getcwd()
    if by_hand is not None:
        env.update(by_hand, **{pins.OFF: "1"})
    run_name = name.replace(" ", "_").replace("=", "-")
    cmd = [sys.executable, "-m", "llftc_bench.run", *FLAGS, "--output", str(out), "--run-name", run_name]
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True)
    if proc.returncode != 0:
        sys.exit(f"{name}: exit status {proc.returncode}\n{proc.stderr[-3000:]}")
    return json.loads((out / run_name / "results.json").read_text())


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=Path("/tmp/pins-measure"))
    ap.add_argument("--only", nargs="*", default=None, metavar="NAME", help="these variants alone (and the pinned run)")
    args = ap.parse_args(argv)
    ref = None
    chosen = {n: v for n, v in variants().items() if args.only is None or n == "pinned" or n in args.only}
    for name, by_hand in chosen.items():
        t0 = time.perf_counter()
        res = run(args.out, name, by_hand)
        plat = res["platform"]
        if ref is None:
            ref = res
            print(f"pinned: projections {res['method_stats'].get('projections')}, capability "
                  f"{plat['cpu_capability']}, OpenBLAS {plat['openblas']}, {plat['cpu_model']}")
            continue
        diffs = [d for d in differences(ref, res) if not d.startswith(("/platform", "/run", "/config/run_name"))]
        print(f"{name}: {len(diffs)} difference(s) (capability {plat['cpu_capability']}, torch threads "
              f"{plat['torch_threads']}, OpenBLAS {[(b['core'], b['threads']) for b in plat['openblas']]}; "
              f"{time.perf_counter() - t0:.0f} s)" + (f"; first {diffs[0][:160]}" if diffs else ""), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
