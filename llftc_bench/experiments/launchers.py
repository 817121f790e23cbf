"""How a sweep's runs are launched: :func:`execute` (one run as a subprocess, its output
appended to a log), and the ``local`` (a thread per run) and ``ray`` (a Ray task per run)
launchers. See :mod:`llftc_bench.cli.compare` for when each is used.

A run imports this checkout's ``llftc_bench`` and, for a method named ``module:Class``, that
module: :func:`run_pythonpath` puts the repository and each such module's folder (where the
driver imported it from) first on the run's PYTHONPATH, on a Ray worker as in a local
subprocess, so a module found through the driver's current folder is found by a run started
anywhere."""

from __future__ import annotations

import os
import shlex
import subprocess
import sys
import time
from collections.abc import Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ThreadPoolExecutor
from concurrent.futures import wait as wait_futures
from pathlib import Path
from typing import Any

from llftc_bench import pins

REPO = Path(__file__).resolve().parents[2]
#: memory each Ray task declares; the smoke run peaks at ~0.65 GB, the default preset is
#: five scenes of the same size, so 1.5 GiB leaves headroom without starving a 2-CPU node
RUN_MEMORY = int(1.5 * 2**30)


def execute(command: Sequence[str], log: str, cwd: str, pythonpath: str,
            pin_env: dict[str, str] | None = None) -> tuple[int, float]:
    """Run ``command`` with its stdout and stderr appended to ``log`` (after a header line);
    returns (exit status, seconds). ``pythonpath`` goes first on PYTHONPATH, so the run
    imports the same ``llftc_bench`` as the sweep; ``pin_env`` (the sweep's
    :func:`llftc_bench.pins.environment`) goes over the environment, so that a Ray task on a
    cluster's worker, which does not inherit the sweep's environment, runs with the sweep's
    pins (or without them, under ``LLFTC_BENCH_NO_PINS``). The one function both launchers run."""
    Path(log).parent.mkdir(parents=True, exist_ok=True)
    env = {**os.environ, **(pin_env or {})}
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


def run_pythonpath(methods: Sequence[str]) -> str:
    """The PYTHONPATH entries a sweep's runs need first: the repository, then the folder of each
    ``module:Class`` method's module among ``methods`` (:func:`llftc_bench.methods.import_root`; the
    sweep's expansion has imported them)."""
    from llftc_bench.methods import import_root

    roots = [str(REPO)]
    for method in methods:
        root = import_root(method)
        if root is not None and str(root) not in roots:
            roots.append(str(root))
    return os.pathsep.join(roots)


class LocalLauncher:
    """A thread per in-flight run, each waiting on its subprocess."""

    def __init__(self, workers: int, pythonpath: str = str(REPO)):
        self.pool = ThreadPoolExecutor(max_workers=workers)
        self.pythonpath = pythonpath

    def start(self, job: Any, cwd: str) -> Future:
        return self.pool.submit(execute, job.command, str(job.log), cwd, self.pythonpath)

    def wait(self, handles: list) -> list[tuple[Any, int, float, str]]:
        done, _ = wait_futures(handles, return_when=FIRST_COMPLETED)
        return [(h, *h.result(), "") for h in done]

    def close(self) -> None:
        self.pool.shutdown(wait=True, cancel_futures=True)


class RayLauncher:
    """Each run a Ray task running :func:`execute` on its worker."""

    def __init__(self, ray: Any, address: str | None, workers: int, pythonpath: str = str(REPO)):
        self.ray = ray
        self.pythonpath = pythonpath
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

    def start(self, job: Any, cwd: str) -> Any:
        return self.task.remote(job.command, str(job.log), cwd, self.pythonpath, pins.environment())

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
