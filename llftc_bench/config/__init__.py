"""Typed run configuration: nested frozen dataclasses, YAML presets, CLI flags, validation.

Owns the :class:`Config` of a run (:mod:`~llftc_bench.config.schema`), its sections
(:mod:`~llftc_bench.config.sections`: env, policy, buffer, eval; a method's section is the
dataclass its class names, :func:`~llftc_bench.config.schema.method_sections`), field declarations and checks (:mod:`~llftc_bench.config.fields`), presets
(:mod:`~llftc_bench.config.presets`), flags (:mod:`~llftc_bench.config.cli`), validation
(:mod:`~llftc_bench.config.validate`) and the config hash (:mod:`~llftc_bench.config.identity`).
A config comes from, in order of precedence (later wins): the dataclass defaults (the
paper's numbers where it gives one), a YAML preset (``configs/default.yaml``,
``configs/paper.yaml``, ``configs/smoke.yaml`` or your own: nested mappings mirroring the
dataclasses, partial, every key checked), then command-line flags (``--method gem
--epochs 3``, dotted flags for sections: ``--policy.lr 0.01``, ``--agem.sample-size 64``,
``--ewc.lambda 10``). :func:`parse_cli` does all three and then :func:`validate`; with no
``--config`` it loads :data:`DEFAULT_PRESET`. :class:`ConfigError` lists every problem at
once, each with the field, the value, what is allowed and where it came from. Importing
this package is light (standard library and PyYAML); the registries that validation checks
against are imported by :func:`validate` and :func:`build_parser` (from ``sim``, ``env``,
``llftc``, ``methods`` and ``protocol``). Only ``cli`` reads a Config.
"""
from __future__ import annotations

from llftc_bench.config.cli import build_parser, parse_cli
from llftc_bench.config.fields import ConfigError
from llftc_bench.config.identity import config_hash, order_id
from llftc_bench.config.presets import CONFIG_DIR, DEFAULT_PRESET, load_preset
from llftc_bench.config.schema import Config, MethodNotLoaded, method_sections
from llftc_bench.config.sections import (
    OPTIMIZERS,
    PAPER_SCENES,
    WANDB_MODES,
    BufferConfig,
    EnvConfig,
    EvalConfig,
    PolicyConfig,
    method_arguments,
)
from llftc_bench.config.validate import validate

__all__ = ["BufferConfig", "CONFIG_DIR", "Config", "ConfigError", "DEFAULT_PRESET", "EnvConfig", "EvalConfig",
           "MethodNotLoaded", "OPTIMIZERS", "PAPER_SCENES", "PolicyConfig", "WANDB_MODES", "build_parser",
           "config_hash", "method_arguments", "method_sections", "order_id", "load_preset", "parse_cli", "validate"]
