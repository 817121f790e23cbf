"""A method's hyperparameters: how a field is declared, which field types a section may use, and
the sections of the shipped learning rules.

A method declares its hyperparameters as a frozen dataclass named by its class (``config =
LastTwoConfig``, ``config_section = "last_two"``); each field is a :func:`setting` (default and
one-line help). The config machinery (:mod:`llftc_bench.config`) turns the section into YAML
keys, ``--last_two.window`` flags, ``--help`` lines, type checks and a place in the config
hash, and passes the fields to the constructor as keyword arguments. :func:`check_section`
refuses, when the method loads, a section the machinery cannot read (not a frozen dataclass, a
field without a default, a field of a type other than :data:`SUPPORTED`), naming the field.

:data:`SHIPPED_SECTIONS` holds the sections of the shipped rules (GEM, EWC and online EWC,
A-GEM, ER, DER++, GDumb, LwF). They are here, not beside each rule, for two reasons: every run's config carries
them (the config hash of every committed result file includes them, so a run keeps its hash),
and ``--help`` lists their flags without importing torch, which every rule's module imports. A
method from outside the package (``--method module:Class``) keeps its section in its own module
and adds it to the config of the runs that use it only. Imports the standard library only.
"""
from __future__ import annotations

import dataclasses
import typing
from dataclasses import dataclass, field
from typing import Any

#: the scalar types a section's field may have; also ``X | None`` and ``tuple[X, ...]`` of them
SCALARS = (bool, int, float, str)
#: the field types the config machinery reads (YAML keys, flags, checks, the hash), as a user writes them
SUPPORTED = "bool, int, float, str, X | None, tuple[X, ...] (X one of bool, int, float, str)"


def setting(default: Any, help: str, *, cli: str | None = None, results: bool = True, arg: str | None = None,
            hash_default: bool = True) -> Any:
    """A config dataclass field with its one-line docstring (``help``, shown by ``--help``).

    ``cli``: the external name when the attribute name cannot be used (``lambda``).
    ``results``: False for fields that cannot change a run's numbers (left out of the config hash).
    ``arg``: in a method's section, the method constructor's keyword when it is not the
    attribute name (``ewc.lambda_`` -> ``ewc_lambda``).
    ``hash_default``: False for a field whose default reproduces what runs did before the
    field existed: left out of the config hash while it holds its default, so result files
    made before it keep their hash (and a sweep does not re-run them).
    """
    return field(default=default, metadata={"help": help, "cli": cli, "results": results, "arg": arg,
                                            "hash_default": hash_default})


def supported(tp: Any) -> bool:
    """Whether the config machinery can read a field of type ``tp``."""
    args = typing.get_args(tp)
    if typing.get_origin(tp) is tuple:
        return len(args) == 2 and args[1] is Ellipsis and args[0] in SCALARS
    if args:  # X | None
        rest = [a for a in args if a is not type(None)]
        return len(args) == 2 and len(rest) == 1 and supported(rest[0])
    return tp in SCALARS


def check_section(cls: Any, owner: str) -> None:
    """Refuse (TypeError, one line naming ``owner`` and the field) a section the config cannot read."""
    if not (isinstance(cls, type) and dataclasses.is_dataclass(cls)):
        raise TypeError(f"{owner}.config = {cls!r}: expected a frozen dataclass of its hyperparameters "
                        "(@dataclass(frozen=True) class ...Config) or None")
    if not cls.__dataclass_params__.frozen:
        raise TypeError(f"{owner}.config = {cls.__name__}: expected a frozen dataclass; declare it "
                        "@dataclass(frozen=True)")
    try:
        hints = typing.get_type_hints(cls)
    except Exception as e:  # an annotation that does not evaluate (a name not imported)
        raise TypeError(f"{owner}.config = {cls.__name__}: its field types cannot be read ({type(e).__name__}: "
                        f"{e}); expected fields of type {SUPPORTED}") from None
    for f in dataclasses.fields(cls):
        if not supported(hints[f.name]):
            shown = hints[f.name].__name__ if isinstance(hints[f.name], type) else str(hints[f.name])
            raise TypeError(f"{owner}.config = {cls.__name__}: field {f.name!r} has type {shown}, "
                            f"which a config cannot hold; expected one of {SUPPORTED}")
        if f.default is dataclasses.MISSING:
            raise TypeError(f"{owner}.config = {cls.__name__}: field {f.name!r} has no default; declare it "
                            "with setting(default, help)")


@dataclass(frozen=True)
class GEMConfig:
    """GEM's projection (``llftc_bench.methods.gem``)."""

    memory_strength: float = setting(0.5, "QP margin, the weight of past tasks' gradients, >= 0 (paper: 0.5)")
    eps: float = setting(1e-3, "regularisation added to G G^T in the dual QP, >= 0 (GEM reference: 1e-3)")
    memory_batch: int | None = setting(None, "entries of each past task's memory per gradient step of G, drawn anew each step; none = all of them", hash_default=False)


@dataclass(frozen=True)
class EWCConfig:
    """EWC's penalty (``llftc_bench.methods.ewc``; ``ewc_online`` uses gamma, ``ewc`` ignores it)."""

    lambda_: float = setting(100.0, "penalty weight, >= 0", cli="lambda", arg="ewc_lambda")
    gamma: float = setting(1.0, "online EWC's decay of the running Fisher, in [0, 1] (1 = no decay)")


@dataclass(frozen=True)
class AGEMConfig:
    """A-GEM's reference gradient (``llftc_bench.methods.agem``)."""

    sample_size: int = setting(256, "past-task entries sampled for the reference gradient (A-GEM paper: 256)")


@dataclass(frozen=True)
class ERConfig:
    """Experience replay's memory batch (``llftc_bench.methods.er``)."""

    replay_batch: int | None = setting(None, "past-task entries drawn per step beside the current task's (ER paper: a memory minibatch as large as the current one); none = train on every entry of the buffer", hash_default=False)


@dataclass(frozen=True)
class DERPPConfig:
    """DER++'s loss weights and memory batch (``llftc_bench.methods.derpp``); Mammoth's values as the
    starting point, not tuned here."""

    alpha: float = setting(0.1, "weight of the MSE between the logits and the stored logits on a memory minibatch, >= 0 (Mammoth: 0.1-0.3)", hash_default=False)
    beta: float = setting(0.5, "weight of the cross-entropy on a second memory minibatch, >= 0 (Mammoth: 0.5)", hash_default=False)
    memory_batch: int | None = setting(None, "past-task entries in each of the two memory minibatches; none = policy.batch_size (every past entry when that is none)", hash_default=False)


@dataclass(frozen=True)
class GDumbConfig:
    """GDumb's training on the memory before each test row (``llftc_bench.methods.gdumb``)."""

    steps: int = setting(500, "optimizer steps of the fresh network on the memory before each test row, >= 1 (of policy.batch_size entries, with policy.optimizer and policy.lr)", arg="fit_steps", hash_default=False)


@dataclass(frozen=True)
class LwFConfig:
    """LwF's distillation (``llftc_bench.methods.lwf``); the paper's values, not tuned here."""

    lambda_: float = setting(1.0, "weight of the distillation loss on the current task's states, >= 0 (Li and Hoiem: 1)", cli="lambda", arg="lwf_lambda", hash_default=False)
    temperature: float = setting(2.0, "distillation temperature T, > 0 (Li and Hoiem: 2)", hash_default=False)


#: the shipped rules' sections by name (the ``config_section`` of their classes), in the order
#: files, ``--help`` and result files list them; every run's config carries them (the later ones'
#: fields at their defaults are out of the config hash, so earlier runs keep theirs)
SHIPPED_SECTIONS: dict[str, type] = {"gem": GEMConfig, "ewc": EWCConfig, "agem": AGEMConfig, "er": ERConfig,
                                     "derpp": DERPPConfig, "gdumb": GDumbConfig, "lwf": LwFConfig}

__all__ = ["AGEMConfig", "DERPPConfig", "ERConfig", "EWCConfig", "GDumbConfig", "GEMConfig", "LwFConfig", "SHIPPED_SECTIONS", "SUPPORTED", "check_section",
           "setting", "supported"]
