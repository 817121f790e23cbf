"""The CPU pins: which instruction paths and how many threads torch, MKL, oneDNN, OpenBLAS and
numpy use, fixed so that a run computes the same bits on every x86-64 machine with AVX2.

These libraries choose their kernels from the processor they find (torch's vectorised ATen
kernels: default, AVX2 or AVX-512; MKL's code path; oneDNN's ISA; OpenBLAS's core type; numpy's
dispatched loops) and split reductions over as many threads as there are cores; each choice
rounds differently. Each reads its choice from an environment variable once, when it loads or
first computes, so :func:`apply` sets them in ``os.environ`` before torch and numpy are
imported: ``llftc_bench/__init__.py`` calls it first, before its own imports (gymnasium loads
numpy). Every entry point imports the package before torch and numpy (``python -m
llftc_bench.run``, ``compare``, ``tune``, ``leaderboard``, ``plot``, the ``benchmarks/``
scripts); subprocesses and local Ray workers inherit the environment, and each run re-pins
at its own import. One home in the package import, rather than a call in each entry module,
because the package import is the one step every entry shares and already precedes torch.

The pins (:data:`ISA_PINS` where the CPU has AVX2 and FMA, :data:`THREAD_PINS` always) replace
the host's values; AVX2, not AVX-512, since every AVX2 machine can run it and an AVX-512
machine is made to compute like an AVX2 one. Measured on this project's machine (AMD EPYC,
AVX2, no AVX-512, 2 cores) by ``benchmarks/pins.py`` (a short GEM run whose projection fires,
``docs/reliability.md`` has the table): the thread pins change its bits (torch's intra-op pool,
unpinned one thread per core, splits its reductions otherwise), and so do
``ATEN_CPU_CAPABILITY`` and ``MKL_CBWR`` against a host's ``default`` or ``COMPATIBLE``; the
others leave them as they are, because there the libraries already take their AVX2 paths
(torch's capability AVX2, OpenBLAS's core Haswell, no AVX-512 in numpy). They are kept for the
machines where they decide: an AVX-512 processor picks AVX-512 kernels in torch, MKL, oneDNN,
OpenBLAS and numpy.

On a CPU without AVX2 or FMA (or not x86-64: ARM) no ISA variable is set (forcing AVX2 kernels
there would stop on an illegal instruction); the threads are pinned and :func:`record` writes
what the libraries chose, but the bits are those of that machine, not the AVX2 ones.

``LLFTC_BENCH_NO_PINS=1`` turns every pin off (the host's environment is used as it is, and
recorded): for measuring what a pin changes. Imports nothing from llftc_bench.
"""
from __future__ import annotations

import ctypes
import os
import platform
import sys

__all__ = ["ISA_PINS", "OFF", "THREAD_PINS", "apply", "conflicts", "enforce", "environment", "has_avx2",
           "pins_on", "record"]

#: the variable that turns the pins off
OFF = "LLFTC_BENCH_NO_PINS"
#: the instruction paths, set on an x86-64 CPU with AVX2 and FMA (numpy's names are those of numpy 2.4's
#: dispatch targets above AVX2; a name another numpy does not know only draws an ImportWarning)
ISA_PINS = {
    "ATEN_CPU_CAPABILITY": "avx2",  # torch's vectorised kernels
    "MKL_CBWR": "AVX2",  # MKL's conditional numerical reproducibility: its AVX2 code path on any AVX2 CPU
    "ONEDNN_MAX_CPU_ISA": "AVX2",  # oneDNN (torch's mkldnn)
    "OPENBLAS_CORETYPE": "Haswell",  # numpy's OpenBLAS: its AVX2 kernels
    "NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL AVX512_SPR",  # numpy's AVX-512 loops
}
#: the thread pools: one thread (a sweep runs one process per core instead)
THREAD_PINS = {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
#: torch's name for the capability that ``ATEN_CPU_CAPABILITY=avx2`` selects
_TORCH_CAPABILITY = "AVX2"

#: the host's values of the pinned variables before :func:`apply` replaced them (None: unset)
HOST: dict[str, str | None] = {}
#: the libraries already imported when :func:`apply` ran (their choices were made before the pins)
LOADED_BEFORE: tuple[str, ...] = ()


def pins_on() -> bool:
    return os.environ.get(OFF, "") not in ("1", "true", "yes")


def _cpu_flags() -> set[str] | None:
    """The CPU's feature flags from ``/proc/cpuinfo`` (Linux); None where they cannot be read."""
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("flags"):
                    return set(line.split(":", 1)[1].split())
    except OSError:
        return None
    return None


def has_avx2() -> bool:
    """True on an x86-64 CPU that reports AVX2 and FMA (what torch's and OpenBLAS's AVX2 kernels
    use); False elsewhere, also where the flags cannot be read (then nothing is forced)."""
    if platform.machine().lower() not in ("x86_64", "amd64"):
        return False
    flags = _cpu_flags()
    return flags is not None and {"avx2", "fma"} <= flags


def targets() -> dict[str, str]:
    """The values the pins set on this machine."""
    return {**(ISA_PINS if has_avx2() else {}), **THREAD_PINS}


def apply() -> dict[str, str]:
    """Set the pins in ``os.environ`` (unless :data:`OFF` is set); returns what was set. Run
    before torch and numpy load: a library already loaded keeps its choice (see :func:`enforce`)."""
    global LOADED_BEFORE
    if not pins_on():
        return {}
    LOADED_BEFORE = tuple(m for m in ("torch", "numpy") if m in sys.modules)
    pins = targets()
    for k, v in pins.items():
        HOST.setdefault(k, os.environ.get(k))
        os.environ[k] = v
    return pins


def environment() -> dict[str, str]:
    """The pin variables as this process has them (and :data:`OFF` when set), for a child
    started where it does not inherit this environment (a Ray task on a cluster's worker)."""
    names = (*ISA_PINS, *THREAD_PINS, OFF)
    return {k: os.environ[k] for k in names if k in os.environ}


def _openblas() -> list[tuple[ctypes.CDLL, str, str]]:
    """Each OpenBLAS library loaded in this process (numpy's, scipy's), with its symbols' prefix
    and suffix (``scipy_openblas_...64_`` in numpy's wheels) and file name, found in ``/proc/self/maps``."""
    try:
        with open("/proc/self/maps") as fh:
            paths = sorted({f for f in (line.split()[-1] for line in fh)
                            if "openblas" in os.path.basename(f) and ".so" in os.path.basename(f)})
    except OSError:
        return []
    out = []
    for path in paths:
        lib = ctypes.CDLL(path)
        for prefix, suffix in (("scipy_openblas_", "64_"), ("scipy_openblas_", ""), ("openblas_", "64_"),
                               ("openblas_", "")):
            if hasattr(lib, f"{prefix}get_num_threads{suffix}"):
                out.append((lib, prefix + "{}" + suffix, os.path.basename(path)))
                break
    return out


def _openblas_state() -> list[dict]:
    out = []
    for lib, name, file in _openblas():
        corename, config = getattr(lib, name.format("get_corename")), getattr(lib, name.format("get_config"))
        corename.restype = config.restype = ctypes.c_char_p
        out.append({"library": file, "core": corename().decode(), "dynamic": b"DYNAMIC_ARCH" in config(),
                    "threads": int(getattr(lib, name.format("get_num_threads"))())})
    return out


def enforce() -> None:
    """One thread in torch (and its MKL) and in every loaded OpenBLAS, also where these were
    loaded before :func:`apply` (a user's script that imported torch first): thread counts, unlike
    the instruction paths, can be set after a library loaded. Nothing when the pins are off."""
    if not pins_on():
        return
    import torch

    torch.set_num_threads(1)  # torch's intra-op pool and MKL's
    for lib, name, _ in _openblas():
        getattr(lib, name.format("set_num_threads"))(1)


def conflicts() -> list[str]:
    """The instruction paths in effect that differ from the pins (torch's capability, OpenBLAS's
    core, numpy's AVX-512 loops): each a library that chose before the pins were set. Empty when
    the pins are off or none is forced on this machine; imports torch only when it is loaded."""
    if not pins_on() or not has_avx2():
        return []
    out = []
    if "torch" in sys.modules:
        import torch

        cap = torch.backends.cpu.get_cpu_capability()
        if cap != _TORCH_CAPABILITY:
            out.append(f"torch's CPU capability is {cap}, expected {_TORCH_CAPABILITY} "
                       f"(ATEN_CPU_CAPABILITY={ISA_PINS['ATEN_CPU_CAPABILITY']})")
    for state in _openblas_state():  # a build for one core (not DYNAMIC_ARCH) has no choice to pin
        if state["dynamic"] and state["core"].lower() != ISA_PINS["OPENBLAS_CORETYPE"].lower():
            out.append(f"OpenBLAS's core is {state['core']}, expected {ISA_PINS['OPENBLAS_CORETYPE']}")
    if "numpy" in sys.modules:
        on = [f for f in ISA_PINS["NPY_DISABLE_CPU_FEATURES"].split() if _numpy_features().get(f)]
        if on:
            out.append(f"numpy dispatches {' '.join(on)} loops, expected none above AVX2")
    return out


def _numpy_features() -> dict[str, bool]:
    try:
        from numpy._core._multiarray_umath import __cpu_features__
    except ImportError:
        return {}
    return dict(__cpu_features__)


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def record() -> dict:
    """What a run's ``results.json`` records under ``platform``: whether the pins were on, the
    pin variables in effect, torch's capability and threads, MKL's threads, each OpenBLAS's core,
    whether it chooses its core at load (``DYNAMIC_ARCH``) and threads, numpy's dispatched features above the baseline, the machine; and, under keys a
    comparison of result files ignores, the CPU's model and the host's values the pins replaced."""
    import torch

    try:  # MKL is linked into libtorch_cpu (torch's x86 wheels); its mode (MKL_CBWR) cannot be read back
        mkl = ctypes.CDLL(os.path.join(os.path.dirname(torch.__file__), "lib", "libtorch_cpu.so")).mkl_get_max_threads
    except (OSError, AttributeError):
        mkl = None
    features = _numpy_features()
    return {
        "pins": "on" if pins_on() else "off",
        "env": {k: os.environ.get(k) for k in (*ISA_PINS, *THREAD_PINS)},
        "cpu_capability": torch.backends.cpu.get_cpu_capability(),
        "torch_threads": torch.get_num_threads(),
        "mkl_threads": int(mkl()) if mkl is not None else None,
        "openblas": _openblas_state(),
        "numpy_dispatch": [f for f in ("X86_V3", "X86_V4", "AVX512_ICL", "AVX512_SPR") if features.get(f)],
        "machine": platform.machine(),
        "avx2": has_avx2(),
        "cpu_model": _cpu_model(),
        "host_env": {k: v for k, v in HOST.items() if v is not None and v != os.environ.get(k)},
    }
