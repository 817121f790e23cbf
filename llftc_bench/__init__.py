"""llftc_bench: a TorchRL benchmark for lifelong learning of mobile-robot task completion
(LLfTC, "Lifelong Learning for Mobile Robot Task Completion") on ManiSkill3 household scenes.

``import llftc_bench`` is light (gymnasium, no ManiSkill, SAPIEN or torch) and registers every
shipped scene with gymnasium (:mod:`llftc_bench.sim.scene.registration`), so that
``gymnasium.make("LLfTC-Kitchen-v0", obs_mode="state", control_mode="discrete",
sim_backend="cpu", render_backend="none")`` works after it alone. The layers are the
subpackages, each importing only those below it: resources (where the shipped configs are) | pins
| registry (:class:`~llftc_bench.registry.LazyRegistry`)
< sim < env < llftc < agents < methods < evaluation < protocol < outputs | config | analysis
(none imports another) < reports (tables, figures) < experiments (sweeps, tuning) < cli
(argument parsing, exit statuses) < the command modules (``run``, ``compare``, ``leaderboard``,
``plot``, ``tune``); ``pyproject.toml``'s import-linter contract checks it. ``__version__`` is the package's one version string
(``pyproject.toml`` reads it from here).

The import first pins the CPU's instruction paths and thread pools (:mod:`llftc_bench.pins`),
before gymnasium loads numpy and before anything loads torch, so that every entry point (each
imports the package first) computes the same bits on every x86-64 machine with AVX2.
"""
from llftc_bench import pins as _pins

_pins.apply()

from llftc_bench.sim.scene import registration as _registration  # noqa: E402  (after the pins: it loads numpy)

__version__ = "0.1.0"

_registration.register()

__all__ = ["__version__"]
