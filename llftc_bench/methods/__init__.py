"""Continual-learning methods: the learning rules that train pi_theta from the shared buffer.

Owns the :class:`~llftc_bench.methods.base.Method` base (the one update step and its
hooks), one module per learning rule (each documents the paper it follows and where it
departs), and the registry :data:`METHODS` (name -> class, the class's module imported on
first use, so listing and checking names imports no torch) with :func:`make_method`, which
builds a method from keyword arguments: the base's (lr, steps, batch_size, seed,
optimizer) plus the method's hyperparameters, the fields of its ``config`` dataclass
(:mod:`~llftc_bench.methods.hyperparameters`). A method is a learning rule only: which
policies a run tests, and whether it learns at all (the ``pi_only`` and ``random``
baselines), is the protocol's business (:mod:`llftc_bench.protocol.plan`).

A method from anywhere: ``--method module.path:ClassName`` (:func:`load_method`) imports the
module, checks that the attribute is a ``Method`` subclass whose ``config`` the config can
read, and registers the class under that string, which a run records as its method (a
sweep's subprocesses and Ray workers import it again from the same string). Adding a
shipped method: its module, and a line in :data:`METHODS` (``"name":
"llftc_bench.methods.module:Class"``); a shipped rule with hyperparameters declares its
section in :data:`~llftc_bench.methods.hyperparameters.SHIPPED_SECTIONS` (every run carries
those, see there). May import ``sim`` and ``llftc`` only.
"""
from __future__ import annotations

import importlib
import inspect
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from llftc_bench.methods.hyperparameters import SHIPPED_SECTIONS, check_section
from llftc_bench.registry import LazyRegistry

if TYPE_CHECKING:
    import torch

    from llftc_bench.methods.base import Method

#: the learning rules by CLI name, in the order ``--help`` lists them; each class is imported
#: on first use (listing and checking names imports no torch)
METHODS = LazyRegistry({
    "gem": "llftc_bench.methods.gem:GEM",
    "finetune": "llftc_bench.methods.finetune:FineTune",
    "ewc": "llftc_bench.methods.ewc:EWC",
    "ewc_online": "llftc_bench.methods.ewc:OnlineEWC",
    "agem": "llftc_bench.methods.agem:AGEM",
    "er": "llftc_bench.methods.er:ER",
    "joint": "llftc_bench.methods.joint:Joint",
    "single": "llftc_bench.methods.single:Single",
    "derpp": "llftc_bench.methods.derpp:DERPP",
    "gdumb": "llftc_bench.methods.gdumb:GDumb",
    "lwf": "llftc_bench.methods.lwf:LwF",
})
#: the classes this package exports, by the module that defines each
_EXPORTS = {"AGEM": "agem", "DERPP": "derpp", "DivergedError": "base", "ER": "er", "GDumb": "gdumb", "LwF": "lwf", "EWC": "ewc", "GEM": "gem", "FineTune": "finetune", "Joint": "joint",
            "Method": "base", "NonFiniteLossError": "base", "OnlineEWC": "ewc", "Single": "single",
            "setting": "hyperparameters"}


def __getattr__(name: str) -> Any:
    """``from llftc_bench.methods import GEM``: the class, its module imported then (PEP 562)."""
    if name in _EXPORTS:
        return getattr(importlib.import_module(f"{__name__}.{_EXPORTS[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


class MethodLoadError(ValueError):
    """A ``--method module:Class`` that cannot be loaded; its message is one line naming what was
    looked up and why it failed."""


#: the prefix of a shipped rule's registry path: its section, if any, is one of SHIPPED_SECTIONS
_SHIPPED = "llftc_bench.methods."


def is_spec(method: str) -> bool:
    """Whether ``method`` names a class by ``module.path:ClassName`` rather than a registry name."""
    return ":" in method


def load_method(method: str) -> type[Method]:
    """The class of ``--method method``: a name in :data:`METHODS`, or ``module.path:ClassName``
    (imported, checked and added to :data:`METHODS` under that string).

    :class:`MethodLoadError` (one line) when the module cannot be imported, has no such
    attribute, the attribute is not a ``Method`` subclass, or its ``config`` is not a section
    the config can read (:func:`~llftc_bench.methods.hyperparameters.check_section`); KeyError
    for an unknown name without ``:``.
    """
    if method in METHODS:
        return METHODS[method]
    if not is_spec(method):
        raise KeyError(method)
    where = f"--method {method!r}"
    module_name, _, attr = method.partition(":")
    if not module_name or not attr.isidentifier():
        raise MethodLoadError(f"{where}: expected module.path:ClassName (a Method subclass in an importable "
                              "module), e.g. mymethods:LastTwo")
    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError as e:
        if e.name is None or not (module_name == e.name or module_name.startswith(e.name + ".")):
            raise MethodLoadError(f"{where}: importing module {module_name!r} failed (ModuleNotFoundError: {e}); "
                                  "install what it imports") from None
        raise MethodLoadError(f"{where}: cannot import module {module_name!r} (ModuleNotFoundError: {e}); expected "
                              f"a module on the Python path (sys.path: the current folder, then PYTHONPATH): put "
                              f"the folder holding {module_name.replace('.', '/')}.py on PYTHONPATH") from None
    except Exception as e:  # any error the module raised while it ran
        raise MethodLoadError(f"{where}: importing module {module_name!r} failed ({type(e).__name__}: {e}); "
                              "fix the module") from None
    from llftc_bench.methods.base import Method

    if not hasattr(module, attr):
        found = sorted(k for k, v in vars(module).items()
                       if isinstance(v, type) and issubclass(v, Method) and v is not Method)
        raise MethodLoadError(f"{where}: module {module_name!r} ({getattr(module, '__file__', None)}) has no "
                              f"attribute {attr!r}; the Method subclasses it holds: {found}")
    cls = getattr(module, attr)
    if not (isinstance(cls, type) and issubclass(cls, Method)):
        what = f"the class {cls.__name__}" if isinstance(cls, type) else f"a {type(cls).__name__}"
        raise MethodLoadError(f"{where}: {module_name}.{attr} is {what}, not a subclass of "
                              "llftc_bench.methods.base.Method; expected a learning rule class")
    try:
        _check_config(cls)
    except TypeError as e:
        raise MethodLoadError(f"{where}: {e}") from None
    METHODS[method] = cls
    return cls


def _check_config(cls: type[Method]) -> None:
    section, config = cls.config_section, cls.config
    owner = f"{cls.__module__}.{cls.__qualname__}"
    if config is None and section is not None and section not in SHIPPED_SECTIONS:
        raise TypeError(f"{owner}.config_section = {section!r} names no section: expected config = its "
                        "hyperparameters' frozen dataclass beside it")
    if config is not None:
        if not (isinstance(section, str) and section.isidentifier()):
            raise TypeError(f"{owner}.config_section = {section!r}: expected the section's name (a Python "
                            f"identifier, e.g. {cls.__name__.lower()!r}) beside config = {getattr(config, '__name__', config)}")
        check_section(config, owner)
        if section in SHIPPED_SECTIONS and config is not SHIPPED_SECTIONS[section]:
            raise TypeError(f"{owner}.config_section = {section!r} is a shipped method's section "
                            f"({SHIPPED_SECTIONS[section].__name__}): name the section of {config.__name__} otherwise")


def own_section(method: str) -> tuple[str, type] | None:
    """The section ``(name, dataclass)`` of ``method``'s hyperparameters when it is not one of the
    sections every run carries (:data:`~llftc_bench.methods.hyperparameters.SHIPPED_SECTIONS`);
    None for a method without one, a baseline or an unknown name. A shipped rule is not
    imported (its section is a shipped one); a ``module:Class`` is loaded (:func:`load_method`)."""
    path = METHODS.path_of(method) if method in METHODS else None
    if path is not None and path.startswith(_SHIPPED):
        return None
    if method not in METHODS and not is_spec(method):
        return None
    cls = load_method(method)
    _check_config(cls)  # a class registered in-process was not checked when it was bound
    if cls.config is None or cls.config_section in SHIPPED_SECTIONS:
        return None
    return cls.config_section, cls.config


def import_root(method: str) -> Path | None:
    """The folder a ``module:Class`` method's module was imported from (the entry of the Python path
    that holds it), for the PYTHONPATH of a sweep's runs; None for a registry name or a module
    without a file."""
    if not is_spec(method):
        return None
    module_name = method.partition(":")[0]
    module = sys.modules.get(module_name) or importlib.import_module(module_name)
    file = getattr(module, "__file__", None)
    if file is None:
        return None
    depth = module_name.count(".") + (1 if Path(file).name == "__init__.py" else 0)
    return Path(file).resolve().parents[depth]


def accepted_arguments(cls: type[Method]) -> list[str]:
    """The keyword arguments ``cls`` takes besides ``net``: its own and those of every
    constructor it passes ``**base`` on to, up to :class:`Method`'s."""
    names: list[str] = []
    for klass in cls.__mro__:
        if "__init__" not in vars(klass):
            continue
        params = inspect.signature(vars(klass)["__init__"]).parameters.values()
        names += [p.name for p in params if p.name not in ("self", "net") and p.kind not in
                  (p.VAR_KEYWORD, p.VAR_POSITIONAL) and p.name not in names]
        if not any(p.kind is p.VAR_KEYWORD for p in params):
            break
    return names


def make_method(name: str, net: torch.nn.Module, **kwargs: Any) -> Method:
    """Build ``METHODS[name](net, **kwargs)`` (``name`` may be ``module:Class``, :func:`load_method`);
    ValueError on an unknown name or argument, listing the valid ones."""
    if name not in METHODS and not is_spec(name):
        raise ValueError(f"unknown method {name!r}; expected one of {sorted(METHODS)} or module.path:ClassName; "
                         "add new ones to METHODS in llftc_bench/methods/__init__.py")
    cls = load_method(name)
    accepted = accepted_arguments(cls)
    unknown = sorted(set(kwargs) - set(accepted))
    if unknown:
        raise ValueError(f"method {name!r} got unknown argument(s) {unknown}; it accepts {accepted}")
    return cls(net, **kwargs)


__all__ = ["METHODS", "MethodLoadError", "import_root", "is_spec", "load_method", "own_section", "AGEM", "DERPP",
           "DivergedError", "ER", "EWC", "GDumb", "LwF",
           "GEM", "FineTune", "Joint", "Method", "NonFiniteLossError", "OnlineEWC", "Single", "accepted_arguments",
           "make_method", "setting"]
