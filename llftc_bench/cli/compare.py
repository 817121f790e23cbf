"""``python -m llftc_bench.compare SWEEP.yaml``: run a sweep of benchmark runs, then the leaderboard.

A sweep file (``baselines/reference.yaml`` is the reference comparison,
``baselines/smoke.yaml`` a 4-run one for tests) lists::

    preset: configs/default.yaml      # the preset every run starts from
    methods: [gem, finetune]          # names in llftc_bench.methods.METHODS
    seeds: [0, 1, 2]
    protocols: [cyclic, sequential]
    orders:                           # task orders by name: scenes, and optionally tasks
      default: {scenes: [kitchen, living], tasks: [pickup_apple, pickup_apple]}
      reversed: {scenes: [living, kitchen]}   # tasks left out: the preset's
    flags: {wandb: disabled, policy.lr: 0.01}  # optional: config values passed to every run

It expands to one run per (method, seed, order, protocol), each the command line
``python -m llftc_bench.run --config PRESET --method M --protocol P --seed S --scenes ...
[--tasks ...] [flags] --output OUT --run-name NAME``. NAME is the runner's own default
(``llftc_bench.cli.run.run_name``: ``<method>-<protocol>-s<seed>-<config_hash>``), so a run made
by hand with the same flags lands in the same folder, and a changed preset or flag makes new
names instead of silently reusing old results. Every run is validated before any is
launched (a typo fails the sweep at once, listing every problem, exit status 2).
A run counts as done only when it exits 0 and its ``results.json`` says ``finished``.

State of ``OUT/NAME`` decides what a run does, so a re-launched sweep only does what is
missing: ``results.json`` with status ``finished`` -> skipped; a ``checkpoint.pt`` but not
finished -> ``--resume OUT/NAME``; a ``results.json`` that is not finished and no
checkpoint -> restarted with ``--overwrite``; nothing -> a fresh run. A run that exits
non-zero is reported with the tail of its log (each run's stdout and stderr are appended
to ``OUT/NAME/log.txt``, one header line per attempt) and does not stop the others; the
sweep then exits 1. A resume that fails keeps failing on every re-launch: fix or delete
the run folder (the message says so).

Launchers: ``local`` runs one subprocess per run, at most ``--workers`` at once.
``ray`` runs each one as a Ray task (``num_cpus=1``, ``memory=`` :data:`RUN_MEMORY`,
no retries: a re-launched sweep resumes instead) that runs the same command with
subprocess on its worker, again at most ``--workers`` in flight. Without
``--ray-address`` it starts a local Ray instance bound to the loopback interface only,
with ``--workers`` CPUs (default: the machine's). With ``--ray-address`` it joins that
cluster; then OUT, the preset and this repository must be at the same paths on every
node (a shared filesystem), since each worker writes ``OUT/NAME`` itself and the
leaderboard is made from OUT on the driver.

At the end the leaderboard is regenerated from OUT into ``--leaderboard-out``
(``llftc_bench.cli.leaderboard.main``) and the sweep's wall time is printed.
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import shlex
import subprocess
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ThreadPoolExecutor
from concurrent.futures import wait as wait_futures
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from llftc_bench.resources import shipped_path

__all__ = [
    "Order",
    "Sweep",
    "SweepError",
    "RunSpec",
    "Job",
    "load_sweep",
    "expand",
    "plan",
    "execute",
    "log_tail",
    "main",
    "RUN_MEMORY",
    "DEFAULT_OUTPUT",
    "DEFAULT_LEADERBOARD_OUT",
    "LAUNCHERS",
]

REPO = Path(__file__).resolve().parents[2]
DEFAULT_OUTPUT = Path("leaderboards/runs")
DEFAULT_LEADERBOARD_OUT = Path("leaderboards")
LAUNCHERS = ("local", "ray")
#: memory each Ray task declares; the smoke run peaks at ~0.65 GB, the default preset is
#: five scenes of the same size, so 1.5 GiB leaves headroom without starving a 2-CPU node
RUN_MEMORY = int(1.5 * 2**30)
#: flags a sweep sets itself; a sweep file's ``flags`` may not set them
MANAGED = ("method", "protocol", "seed", "scenes", "tasks", "output", "run_name", "resume", "overwrite")
SWEEP_KEYS = ("preset", "methods", "seeds", "protocols", "orders", "flags")
RAY_HINT = "pip install -e '.[ray]'"


class SweepError(ValueError):
    """An invalid sweep file or run; ``problems`` holds one line per problem."""

    def __init__(self, problems: Sequence[str]):
        self.problems = list(problems)
        super().__init__("\n  - ".join([f"{len(self.problems)} sweep problem(s):", *self.problems]))


@dataclass(frozen=True)
class Order:
    """A named task order: the scenes in order and their goal tasks (None: the preset's)."""

    name: str
    scenes: tuple[str, ...]
    tasks: tuple[str, ...] | None = None


@dataclass(frozen=True)
class Sweep:
    """A parsed sweep file: the grid of runs is methods x seeds x orders x protocols."""

    path: Path
    preset: Path
    methods: tuple[str, ...]
    seeds: tuple[int, ...]
    protocols: tuple[str, ...]
    orders: tuple[Order, ...]
    flags: Mapping[str, Any]


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep: its name, grid coordinates, and its flags for ``llftc_bench.run``
    (everything but ``--output``, ``--run-name``, ``--resume``, ``--overwrite``)."""

    name: str
    method: str
    protocol: str
    seed: int
    order: str
    args: tuple[str, ...]


@dataclass(frozen=True)
class Job:
    """What to do with one run: ``action`` is skip, fresh, resume or restart; ``command``
    the full command line (empty for skip); ``run_dir`` and ``log`` where it writes."""

    spec: RunSpec
    action: str
    command: tuple[str, ...]
    run_dir: Path
    log: Path


# ----------------------------------------------------------------------------- sweep file


def _resolve(path: str, base: Path) -> Path:
    """A path from a sweep file: absolute, else relative to the sweep file's folder, the
    current directory, the repository root or (``configs/...``) the shipped configs (the first
    that exists; else the first)."""
    p = Path(path)
    if p.is_absolute():
        return p
    candidates = [base / p, Path.cwd() / p, REPO / p, shipped_path(p)]  # the last: configs/ of a wheel
    return next((c.resolve() for c in candidates if c.exists()), candidates[0].resolve())


def _str_list(raw: Mapping, key: str, problems: list[str], where: str) -> tuple[str, ...]:
    v = raw.get(key)
    if not isinstance(v, list) or not v or not all(isinstance(x, str) and x for x in v):
        problems.append(f"{where}{key} = {v!r}: expected a non-empty list of names, e.g. {key}: [a, b]")
        return ()
    if len(set(v)) != len(v):
        problems.append(f"{where}{key} = {v!r}: a name is listed twice; list each once")
    return tuple(v)


def load_sweep(path: str | Path) -> Sweep:
    """Read and check a sweep file; :class:`SweepError` lists every problem, naming the file.

    Only the file's shape is checked here (keys, types, that the preset exists); whether
    each run's config is valid is :func:`expand`'s job (it asks ``llftc_bench.config``).
    """
    path = Path(path)
    try:
        raw = yaml.safe_load(path.read_text())
    except FileNotFoundError:
        shipped = sorted(str(p.relative_to(REPO)) for p in (REPO / "baselines").glob("*.yaml"))
        raise SweepError([f"sweep file {str(path)!r}: no such file; shipped sweeps: {shipped}"]) from None
    except yaml.YAMLError as e:
        raise SweepError([f"sweep file {path}: not valid YAML: {e}"]) from None
    where = f"{path}: "
    if not isinstance(raw, dict):
        raise SweepError([f"{where}expected a mapping with keys {list(SWEEP_KEYS)}, got {type(raw).__name__}"])
    problems = [f"{where}unknown key {k!r}; allowed keys: {list(SWEEP_KEYS)}" for k in raw if k not in SWEEP_KEYS]
    preset = raw.get("preset")
    preset_path = Path()
    if not isinstance(preset, str) or not preset:
        problems.append(f"{where}preset = {preset!r}: expected a preset path, e.g. preset: configs/default.yaml")
    else:
        preset_path = _resolve(preset, path.parent)
        if not preset_path.is_file():
            problems.append(
                f"{where}preset = {preset!r}: no such file (looked next to the sweep file, in the "
                f"current directory and in {REPO})"
            )
    methods = _str_list(raw, "methods", problems, where)
    protocols = _str_list(raw, "protocols", problems, where)
    seeds = raw.get("seeds")
    if (
        not isinstance(seeds, list)
        or not seeds
        or not all(isinstance(s, int) and not isinstance(s, bool) for s in seeds)
    ):
        problems.append(f"{where}seeds = {seeds!r}: expected a non-empty list of integers, e.g. seeds: [0, 1, 2]")
        seeds = []
    elif len(set(seeds)) != len(seeds):
        problems.append(f"{where}seeds = {seeds!r}: a seed is listed twice; list each once")
    orders: list[Order] = []
    raw_orders = raw.get("orders")
    if not isinstance(raw_orders, dict) or not raw_orders:
        problems.append(
            f"{where}orders = {raw_orders!r}: expected a mapping of order names to "
            "{scenes: [...], tasks: [...]}, e.g. orders: {default: {scenes: [kitchen, living]}}"
        )
    else:
        for name, o in raw_orders.items():
            w = f"{where}orders.{name}."
            if not isinstance(o, dict) or set(o) - {"scenes", "tasks"} or "scenes" not in o:
                problems.append(f"{w[:-1]} = {o!r}: expected {{scenes: [...]}} with an optional tasks: [...]")
                continue
            scenes = _str_list(o, "scenes", [], w) or None
            if scenes is None:
                problems.append(f"{w}scenes = {o['scenes']!r}: expected a non-empty list of scene names or paths")
                continue
            tasks = None
            if "tasks" in o:
                tasks = (
                    tuple(o["tasks"])
                    if isinstance(o["tasks"], list) and all(isinstance(t, str) and t for t in o["tasks"])
                    else None
                )
                if tasks is None or len(tasks) != len(scenes):
                    problems.append(
                        f"{w}tasks = {o['tasks']!r}: expected one task name per scene "
                        f"({len(scenes)}), or leave tasks out for the preset's"
                    )
                    continue
            orders.append(Order(str(name), scenes, tasks))
    flags = raw.get("flags") or {}
    if not isinstance(flags, dict):
        problems.append(
            f"{where}flags = {flags!r}: expected a mapping of config names to values, "
            "e.g. flags: {{wandb: disabled, policy.lr: 0.01}}"
        )
        flags = {}
    for k in flags:
        if str(k).replace("-", "_") in MANAGED:
            problems.append(
                f"{where}flags.{k}: set by the sweep itself; use methods/seeds/protocols/orders "
                f"or compare's --output instead (managed: {list(MANAGED)})"
            )
    if problems:
        raise SweepError(problems)
    return Sweep(path, preset_path, methods, tuple(seeds), protocols, tuple(orders), dict(flags))


def _flag_args(name: str, value: Any) -> list[str]:
    """A config value as ``llftc_bench.run`` flags: lists comma-joined, booleans as
    ``--x``/``--no-x``, None as ``none``."""
    flag = "--" + str(name).replace("_", "-")
    if isinstance(value, bool):
        return [flag if value else "--no-" + flag[2:]]
    if value is None:
        return [flag, "none"]
    if isinstance(value, list | tuple):
        return [flag, ",".join(map(str, value))]
    return [flag, str(value)]


def expand(sweep: Sweep) -> list[RunSpec]:
    """The sweep's runs in grid order (method, seed, order, protocol), each validated by
    ``llftc_bench.config.parse_cli`` and named by ``llftc_bench.cli.run.run_name``.

    Raises :class:`SweepError` listing every invalid run (with the config's own message) and
    any two runs that would share a folder. Imports the config registries (torch, SAPIEN):
    a few seconds once.
    """
    from llftc_bench.cli.run import run_name
    from llftc_bench.config import ConfigError, parse_cli

    runs: list[RunSpec] = []
    problems: list[str] = []
    seen: dict[str, str] = {}
    extra = [a for k, v in sweep.flags.items() for a in _flag_args(k, v)]
    for method, seed, order, protocol in itertools.product(sweep.methods, sweep.seeds, sweep.orders, sweep.protocols):
        args = [
            "--config",
            str(sweep.preset),
            "--method",
            method,
            "--protocol",
            protocol,
            "--seed",
            str(seed),
            "--scenes",
            ",".join(order.scenes),
        ]
        if order.tasks is not None:
            args += ["--tasks", ",".join(order.tasks)]
        args += extra
        label = f"method={method} seed={seed} order={order.name} protocol={protocol}"
        try:
            cfg = parse_cli(args)
        except ConfigError as e:
            problems.append(f"{label}: " + "; ".join(e.problems))
            continue
        except SystemExit:  # argparse: unknown flag (it printed the usage line to stderr)
            problems.append(
                f"{label}: llftc_bench.run rejects the flags {extra} (see the message above); "
                f"fix the sweep file's flags"
            )
            continue
        name = run_name(cfg)
        if name in seen:
            problems.append(
                f"{label} and {seen[name]} are the same run {name} (same config and seed); "
                "make the orders differ or drop one"
            )
            continue
        seen[name] = label
        runs.append(RunSpec(name, method, protocol, seed, order.name, tuple(args)))
    if problems:
        raise SweepError([f"{sweep.path}: {p}" for p in problems])
    return runs


def _status(run_dir: Path) -> str | None:
    """The ``status`` of ``run_dir/results.json``; None without one, ``unreadable`` if corrupt."""
    f = run_dir / "results.json"
    if not f.exists():
        return None
    try:
        return str(json.loads(f.read_text()).get("status"))
    except (OSError, ValueError, AttributeError):
        return "unreadable"


def plan(spec: RunSpec, output: Path, python: str = sys.executable) -> Job:
    """What to do with ``spec`` given the state of ``output/spec.name`` (see the module doc)."""
    run_dir = output / spec.name
    base = [python, "-m", "llftc_bench.run", *spec.args, "--output", str(output), "--run-name", spec.name]
    status = _status(run_dir)
    if status == "finished":
        action, extra = "skip", None
    elif (run_dir / "checkpoint.pt").exists():
        action, extra = "resume", ["--resume", str(run_dir)]
    elif status is not None:
        action, extra = "restart", ["--overwrite"]
    else:
        action, extra = "fresh", []
    command = () if extra is None else tuple(base + extra)
    return Job(spec, action, command, run_dir, run_dir / "log.txt")


# ----------------------------------------------------------------------------- executing


def execute(command: Sequence[str], log: str, cwd: str, pythonpath: str) -> tuple[int, float]:
    """Run ``command`` with its stdout and stderr appended to ``log`` (after a header line);
    returns (exit status, seconds). ``pythonpath`` goes first on PYTHONPATH, so the run
    imports the same ``llftc_bench`` as the sweep. The one function both launchers run."""
    Path(log).parent.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (pythonpath, env.get("PYTHONPATH")) if p)
    t0 = time.perf_counter()
    with open(log, "a") as fh:
        fh.write(f"\n# {time.strftime('%Y-%m-%d %H:%M:%S')} {shlex.join(command)}\n")
        fh.flush()
        try:
            rc = subprocess.run(list(command), stdout=fh, stderr=subprocess.STDOUT, cwd=cwd, env=env).returncode
        except OSError as e:
            fh.write(f"llftc_bench.compare: could not start the run: {e}\n")
            rc = 127
    return rc, time.perf_counter() - t0


def log_tail(log: Path, lines: int = 15) -> str:
    """The last ``lines`` lines of a run's log, progress-bar redraws (``\\r``) collapsed."""
    try:
        text = log.read_text(errors="replace")
    except OSError as e:
        return f"(no log: {e})"
    rows = [row.rsplit("\r", 1)[-1] for row in text.splitlines()]
    rows = [r for r in rows if r.strip()]
    return "\n".join(rows[-lines:])


class _LocalLauncher:
    """A thread per in-flight run, each waiting on its subprocess."""

    def __init__(self, workers: int):
        self.pool = ThreadPoolExecutor(max_workers=workers)

    def start(self, job: Job, cwd: str) -> Future:
        return self.pool.submit(execute, job.command, str(job.log), cwd, str(REPO))

    def wait(self, handles: list) -> list[tuple[Any, int, float, str]]:
        done, _ = wait_futures(handles, return_when=FIRST_COMPLETED)
        return [(h, *h.result(), "") for h in done]

    def close(self) -> None:
        self.pool.shutdown(wait=True, cancel_futures=True)


class _RayLauncher:
    """Each run a Ray task running :func:`execute` on its worker."""

    def __init__(self, ray: Any, address: str | None, workers: int):
        self.ray = ray
        if address:
            ray.init(address=address, log_to_driver=False)
        else:
            # address="local": always a new instance, never a cluster found via RAY_ADDRESS or /tmp/ray
            ray.init(
                address="local",
                num_cpus=workers,
                include_dashboard=False,
                _node_ip_address="127.0.0.1",
                log_to_driver=False,
            )
            gcs = ray.get_runtime_context().gcs_address
            if not gcs.startswith("127.0.0.1:"):
                ray.shutdown()
                raise RuntimeError(
                    f"the local Ray instance bound {gcs}, expected the loopback 127.0.0.1; set "
                    "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0 before Ray is imported (compare does this "
                    "when it imports Ray itself), or pass --ray-address of a cluster you started"
                )
        self.task = ray.remote(num_cpus=1, memory=RUN_MEMORY, max_retries=0)(execute)

    def start(self, job: Job, cwd: str) -> Any:
        return self.task.remote(job.command, str(job.log), cwd, str(REPO))

    def wait(self, handles: list) -> list[tuple[Any, int, float, str]]:
        done, _ = self.ray.wait(handles, num_returns=1)
        out = []
        for h in done:
            try:
                rc, secs = self.ray.get(h)
                out.append((h, rc, secs, ""))
            except Exception as e:  # the task itself died (worker killed, node lost): report, go on
                out.append((h, -1, float("nan"), f"Ray task failed: {type(e).__name__}: {e}"))
        return out

    def close(self) -> None:
        self.ray.shutdown()


def import_ray(local: bool) -> Any:
    """``import ray`` (None when it is not installed). For a local instance, first make
    Ray bind the loopback only: Ray 2.60 listens on the node's outward IP unless its
    ``ENABLE_RAY_CLUSTER`` constant (env ``RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER``) is off, read
    when ``ray`` is first imported."""
    if local and "ray" not in sys.modules:
        os.environ.setdefault("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")
    try:
        import ray
    except ImportError:
        return None
    return ray


# ----------------------------------------------------------------------------- driving


def _drive(launcher: Any, jobs: list[Job], workers: int, say: Callable[[str], None]) -> list[Job]:
    """Launch ``jobs`` at most ``workers`` at a time; one progress line per change. Returns
    the failed jobs (each reported with its log's tail as it fails)."""
    queue = list(jobs)
    running: dict[Any, Job] = {}
    done, failed = 0, []
    cwd = str(Path.cwd())

    def line(event: str) -> None:
        say(f"[{done}/{len(jobs)} done | {len(running)} running | {len(failed)} failed | {len(queue)} queued] {event}")

    def start_next() -> None:
        job = queue.pop(0)
        running[launcher.start(job, cwd)] = job
        line(f"start {job.action:7s} {job.spec.name}")

    while queue and len(running) < workers:
        start_next()
    while running:
        for handle, rc, secs, why in launcher.wait(list(running)):
            job = running.pop(handle)
            status = _status(job.run_dir)
            if rc == 0 and status == "finished":
                done += 1
                line(f"done    {job.spec.name} ({secs:.1f} s)")
            else:
                # exit 0 without a finished result happens too (a resume from a checkpoint of the
                # last step whose results.json still said running); it is not a result
                failed.append(job)
                why_not = f"exit status {rc}" if rc != 0 else f"exit status 0 but results.json status {status!r}"
                line(f"FAILED  {job.spec.name}: {why_not} after {secs:.1f} s; log {job.log}")
                say("    | " + (why or log_tail(job.log)).replace("\n", "\n    | "))
                if job.action == "resume":
                    say(
                        f"    a failed resume fails again on the next sweep: fix it, or remove {job.run_dir} "
                        "to start the run afresh"
                    )
            if queue:
                start_next()
    return failed


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m llftc_bench.compare",
        description="Run a sweep of llftc_bench runs (skipping finished ones, resuming "
        "interrupted ones), then regenerate the leaderboard.",
    )
    p.add_argument("sweep", type=Path, help="sweep file, e.g. baselines/reference.yaml")
    p.add_argument(
        "--launcher",
        choices=LAUNCHERS,
        default="local",
        help="local: a subprocess per run; ray: a Ray task per run (default: local)",
    )
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        help="runs at once (default: os.cpu_count(); with --ray-address, the cluster's CPUs)",
    )
    p.add_argument(
        "--ray-address",
        default=None,
        help="a Ray cluster to join (OUT must then be on a shared filesystem); default: a local "
        "instance on 127.0.0.1 with --workers CPUs",
    )
    p.add_argument(
        "--output", type=Path, default=DEFAULT_OUTPUT, help=f"folder of the run folders (default: {DEFAULT_OUTPUT})"
    )
    p.add_argument(
        "--leaderboard-out",
        type=Path,
        default=DEFAULT_LEADERBOARD_OUT,
        help=f"where the leaderboard is regenerated (default: {DEFAULT_LEADERBOARD_OUT})",
    )
    p.add_argument("--dry-run", action="store_true", help="print each run's action and command; launch nothing")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """CLI entry point: 0 when every run finished, 1 when any failed, 2 for an invalid sweep."""
    args = _parser().parse_args(argv)

    def say(msg: str) -> None:
        print(msg, flush=True)

    if args.workers is not None and args.workers < 1:
        print(f"llftc_bench.compare: error: --workers {args.workers}: expected at least 1", file=sys.stderr)
        return 2
    ray = import_ray(local=args.ray_address is None) if args.launcher == "ray" else None
    if args.launcher == "ray" and ray is None:
        print(
            f"llftc_bench.compare: error: --launcher ray needs Ray, which is not installed (import ray failed). "
            f"Fix: {RAY_HINT}, or use --launcher local",
            file=sys.stderr,
        )
        return 2
    t0 = time.perf_counter()
    try:
        runs = expand(load_sweep(args.sweep))
    except SweepError as e:
        print(f"llftc_bench.compare: error: {e}", file=sys.stderr)
        return 2
    output = args.output.resolve()
    jobs = [plan(r, output) for r in runs]
    todo = [j for j in jobs if j.action != "skip"]
    counts = {a: sum(j.action == a for j in jobs) for a in ("skip", "fresh", "resume", "restart")}
    say(
        f"{args.sweep}: {len(jobs)} runs in {output}: {counts['skip']} finished (skipped), {counts['fresh']} new, "
        f"{counts['resume']} to resume, {counts['restart']} to restart"
    )
    if args.dry_run:
        for j in jobs:
            say(f"{j.action:7s} {j.spec.name}" + (f"\n        {shlex.join(j.command)}" if j.command else ""))
        return 0
    failed: list[Job] = []
    if todo:
        if ray is not None:
            try:
                launcher: Any = _RayLauncher(ray, args.ray_address, args.workers or os.cpu_count() or 1)
            except (RuntimeError, ConnectionError) as e:
                print(f"llftc_bench.compare: error: {e}", file=sys.stderr)
                return 2
            workers = args.workers or int(ray.cluster_resources().get("CPU", 1))
        else:
            workers = args.workers or os.cpu_count() or 1
            launcher = _LocalLauncher(workers)
        say(f"launcher {args.launcher}, {workers} worker(s)")
        try:
            failed = _drive(launcher, todo, workers, say)
        except KeyboardInterrupt:
            say("interrupted: runs save a checkpoint on Ctrl-C; run the same command again to resume them")
            raise
        finally:
            launcher.close()
    from llftc_bench.cli import leaderboard

    lb_rc = leaderboard.main(["--runs", str(output), "--out", str(args.leaderboard_out)])
    wall = time.perf_counter() - t0
    say(
        f"sweep wall time: {wall:.1f} s ({len(todo)} run(s) launched with {args.launcher}, "
        f"{len(jobs) - len(todo)} skipped, {len(failed)} failed)"
    )
    if failed:
        say(
            "failed runs (see each log.txt; re-run the same command to retry them):\n"
            + "\n".join(f"  {j.spec.name}: {j.log}" for j in failed)
        )
        return 1
    return 0 if lb_rc == 0 else lb_rc


if __name__ == "__main__":
    sys.exit(main())
