"""The CPU pins (llftc_bench.pins): which variables are set where, that a subprocess run has them
in effect (its results.json), that real GEM runs whose projection fires give the same result
file under different host settings once pinned, that the pin is no no-op (unpinned ``default``
kernels give other bits), and that a run whose torch chose its kernels first is refused."""
from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys

import pytest
from conftest import REPO, repo_env

from llftc_bench import pins

#: a short real GEM run whose projection fires (benchmarks/pins.py measures the same run)
GEM = ["--method", "gem", "--config", "configs/smoke.yaml", "--epochs", "2", "--env.max-actions", "60",
       "--policy.steps", "8", "--wandb", "disabled", "--run-name", "r"]
PIN_VARS = (*pins.ISA_PINS, *pins.THREAD_PINS, pins.OFF)


def _differences():
    spec = importlib.util.spec_from_file_location("same_results", REPO / "benchmarks" / "same_results.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.differences


def _host(**values: str) -> dict[str, str]:
    """The test's environment for a subprocess, with the pin variables replaced by ``values``."""
    env = {k: v for k, v in repo_env().items() if k not in PIN_VARS}
    return {**env, **values}


@pytest.mark.parametrize("machine, flags, isa", [
    ("x86_64", {"avx2", "fma", "sse4_2"}, True),
    ("x86_64", {"avx", "sse4_2"}, False),  # no AVX2: forcing avx2 kernels would stop on an illegal instruction
    ("x86_64", {"avx2"}, False),  # AVX2 without FMA (torch's and OpenBLAS's AVX2 kernels use FMA)
    ("x86_64", None, False),  # flags unreadable: nothing forced
    ("aarch64", {"avx2", "fma"}, False),
])
def test_targets_force_the_instruction_paths_only_on_an_avx2_fma_x86_cpu(monkeypatch, machine, flags, isa):
    monkeypatch.setattr(pins.platform, "machine", lambda: machine)
    monkeypatch.setattr(pins, "_cpu_flags", lambda: flags)
    want = {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
    if isa:
        want |= {"ATEN_CPU_CAPABILITY": "avx2", "MKL_CBWR": "AVX2", "ONEDNN_MAX_CPU_ISA": "AVX2",
                 "OPENBLAS_CORETYPE": "Haswell", "NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL AVX512_SPR"}
    assert pins.targets() == want


def _probe(env: dict[str, str]) -> dict:
    code = ("import llftc_bench, json, numpy, torch\nfrom llftc_bench import pins\n"
            "print(json.dumps(pins.record()))")
    p = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120, cwd=REPO)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout)


@pytest.mark.skipif(not pins.has_avx2(), reason="the instruction pins apply to x86-64 CPUs with AVX2 and FMA")
def test_the_package_import_replaces_the_hosts_values_and_no_pins_keeps_them():
    host = {"ATEN_CPU_CAPABILITY": "default", "OPENBLAS_NUM_THREADS": "4", "OMP_NUM_THREADS": "4"}
    on = _probe(_host(**host))
    assert on["pins"] == "on" and on["env"] == {**pins.ISA_PINS, **pins.THREAD_PINS}
    assert on["cpu_capability"] == "AVX2" and on["torch_threads"] == 1
    assert [b["threads"] for b in on["openblas"]] == [1] * len(on["openblas"]) and on["openblas"]
    assert {b["core"] for b in on["openblas"]} == {"Haswell"}
    assert on["host_env"] == host
    off = _probe(_host(**host, LLFTC_BENCH_NO_PINS="1"))
    assert off["pins"] == "off" and off["cpu_capability"] == "DEFAULT" and off["host_env"] == {}
    assert off["env"]["ATEN_CPU_CAPABILITY"] == "default" and off["env"]["MKL_CBWR"] is None
    if (os.cpu_count() or 1) > 1:  # the host's 4 threads (at most one per core)
        assert off["torch_threads"] > 1 and max(b["threads"] for b in off["openblas"]) > 1


@pytest.mark.skipif(not pins.has_avx2(), reason="the instruction pins apply to x86-64 CPUs with AVX2 and FMA")
def test_a_run_whose_torch_chose_its_kernels_before_the_pins_is_refused_before_anything_is_written(tmp_path):
    out = tmp_path / "runs"
    code = ("import sys, torch\ntorch.backends.cpu.get_cpu_capability()  # chosen now, under the host's value\n"
            "from llftc_bench.cli.run import main\n"
            f"sys.exit(main(['--config', 'configs/smoke.yaml', '--output', {str(out)!r}]))")
    p = subprocess.run([sys.executable, "-c", code], env=_host(ATEN_CPU_CAPABILITY="default"), capture_output=True,
                       text=True, timeout=120, cwd=REPO)
    assert p.returncode == 2, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and "torch's CPU capability is DEFAULT, expected AVX2" in lines[0], p.stderr
    assert "import llftc_bench before torch" in lines[0] and "LLFTC_BENCH_NO_PINS=1" in lines[0]
    assert not out.exists()


@pytest.mark.slow
@pytest.mark.skipif(not pins.has_avx2(), reason="the instruction pins apply to x86-64 CPUs with AVX2 and FMA")
def test_gem_runs_are_identical_under_any_host_capability_and_thread_count_once_pinned(tmp_path):
    """Three real GEM runs at once: pinned under host ``default`` kernels and 4 BLAS/OpenMP threads,
    pinned under host ``avx2`` and 1 thread, and unpinned under ``default`` and 1 thread."""
    hosts = {
        "default-4": _host(ATEN_CPU_CAPABILITY="default", OPENBLAS_NUM_THREADS="4", MKL_NUM_THREADS="4",
                           OMP_NUM_THREADS="4"),
        "avx2-1": _host(ATEN_CPU_CAPABILITY="avx2", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1",
                        OMP_NUM_THREADS="1"),
        "unpinned-default-1": _host(ATEN_CPU_CAPABILITY="default", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1",
                                    OMP_NUM_THREADS="1", LLFTC_BENCH_NO_PINS="1"),
    }
    procs = {name: subprocess.Popen([sys.executable, "-m", "llftc_bench.run", *GEM, "--output", str(tmp_path / name)],
                                    env=env, cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
             for name, env in hosts.items()}
    for name, p in procs.items():
        _, err = p.communicate(timeout=600)
        assert p.returncode == 0, f"{name}: {err[-2000:]}"
    res = {name: json.loads((tmp_path / name / "r" / "results.json").read_text()) for name in hosts}
    a, b, c = res["default-4"], res["avx2-1"], res["unpinned-default-1"]
    assert a["method_stats"]["projections"] > 0  # GEM's projection fired: its QP and products are in the bits
    assert a["platform"]["cpu_capability"] == "AVX2" and a["platform"]["torch_threads"] == 1
    assert a["platform"]["host_env"]["ATEN_CPU_CAPABILITY"] == "default"
    assert {x["threads"] for x in a["platform"]["openblas"]} == {1}
    assert c["platform"]["pins"] == "off" and c["platform"]["cpu_capability"] == "DEFAULT"
    differences = _differences()
    assert differences(a, b) == []  # host_env, cpu_model and wall times are ignored
    diffs = differences(a, c)
    plat = [d for d in diffs if d.startswith("/platform")]
    rest = [d for d in diffs if not d.startswith("/platform")]
    assert plat and rest, diffs  # the unpinned default kernels compute other numbers
    assert any(d.startswith("/episodes[") and d.split(":")[0].endswith("/loss") for d in rest), rest[:5]


def test_a_sweeps_task_runs_with_the_sweeps_pin_variables(tmp_path):
    """``execute`` (what a Ray task on a cluster's worker runs) puts the sweep's pin variables
    over the worker's environment, LLFTC_BENCH_NO_PINS included."""
    from llftc_bench.experiments.launchers import execute

    log = tmp_path / "log"
    code = "import os; print([os.environ.get(k) for k in ('OMP_NUM_THREADS', 'LLFTC_BENCH_NO_PINS')])"
    rc, _ = execute([sys.executable, "-c", code], str(log), str(tmp_path), str(REPO),
                    {"OMP_NUM_THREADS": "3", "LLFTC_BENCH_NO_PINS": "1"})
    assert rc == 0 and log.read_text().splitlines()[-1] == "['3', '1']"
    assert pins.environment()["OMP_NUM_THREADS"] == "1"  # this (pinned) test process's, what compare passes


def test_results_json_reads_and_writes_platform_and_an_older_file_has_none():
    from llftc_bench.protocol.results import RunResults

    d = json.loads((REPO / "leaderboards/goals/runs/gem-sequential-s0-3a7dd36b4162-oe233/results.json").read_text())
    assert "platform" not in d and RunResults.from_json(d).meta.platform == {}
    assert "platform" not in RunResults.from_json(d).to_json()  # an older file is written back as it was
    plat = {"pins": "on", "cpu_capability": "AVX2", "torch_threads": 1}
    r = RunResults.from_json({**d, "platform": plat})
    assert r.meta.platform == plat and r.to_json()["platform"] == plat
