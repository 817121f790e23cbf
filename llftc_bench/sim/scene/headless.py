"""Building a scene that nothing renders, without starting a renderer.

Two things start SAPIEN's Vulkan context when a CPU scene is built with
``render_backend="none"``; with the software driver (lavapipe) that maps LLVM and costs
about 130 MB of resident memory in all, a sixth of a default run's peak, for nothing:

- ManiSkill's backend parsing builds ``sapien.Device("cpu")`` as the *simulation* device,
  and building a ``sapien.Device`` enumerates the render devices (about 55 MB). All
  ManiSkill asks of it on the CPU is ``is_cuda()``: :func:`cpu_scene_without_renderer`
  has the parsing return :class:`CpuSimDevice` instead, for the length of a ``with`` block
  around the env's construction.

- ManiSkill and SAPIEN's builders create a ``sapien.render.RenderMaterial`` for every
  visual shape as they record it (the walls' colour, the Fetch URDF's materials, the
  ground's texture), even when the scene has no render system and the visuals are never
  built (ManiSkill skips them when ``scene.can_render()`` is false); the first material
  starts the context.

:func:`without_render_materials` replaces the material and texture classes with
:class:`Unrendered`, a plain object that takes any argument and attribute, in the modules
that build them, for the length of a ``with`` block around the scene's build; outside it
(and when the scene renders: videos) nothing changes. Physics does not see visuals.
"""
from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import mani_skill.envs.sapien_env as sapien_env
import sapien
import sapien.pysapien
import sapien.wrapper.urdf_loader as urdf_loader
import torch
from mani_skill.envs.utils.system.backend import BackendInfo, render_backend_name_mapping

#: (module, name) of every material/texture class a scene build looks up at call time: the
#: ``sapien.render`` package (ManiSkill's builders, ours), the C++ module's ``render``
#: (SAPIEN's actor builder) and the URDF loader's own imports
_TARGETS = tuple((module, name) for module in (sapien.render, sapien.pysapien.render, urdf_loader)
                 for name in ("RenderMaterial", "RenderTexture2D"))


class Unrendered:
    """Stands in for a render material or texture of a scene without a renderer."""

    def __init__(self, *args, **kwargs):
        pass


@contextmanager
def without_render_materials(active: bool = True) -> Iterator[None]:
    """Inside the block, materials and textures are :class:`Unrendered` (when ``active``)."""
    if not active:
        yield
        return
    saved = [(module, name, getattr(module, name)) for module, name in _TARGETS]
    for module, name, _ in saved:
        setattr(module, name, Unrendered)
    try:
        yield
    finally:
        for module, name, original in saved:
            setattr(module, name, original)


class CpuSimDevice:
    """The simulation device of a CPU scene as ManiSkill uses it (``is_cuda()``), without
    building a ``sapien.Device``."""

    def is_cuda(self) -> bool:
        return False

    def is_cpu(self) -> bool:
        return True

    def __repr__(self) -> str:
        return "CpuSimDevice()"


@contextmanager
def cpu_scene_without_renderer() -> Iterator[None]:
    """Inside the block, ManiSkill's backend parsing gives a CPU scene without a renderer
    (``sim_backend`` cpu, ``render_backend`` none) a :class:`CpuSimDevice`; every other
    combination is parsed as usual."""
    original = sapien_env.parse_sim_and_render_backend

    def parse(sim_backend: str, render_backend: str) -> BackendInfo:
        if sim_backend in ("cpu", "physx_cpu") and render_backend in ("none", None):
            return BackendInfo(device=torch.device("cpu"), sim_device=CpuSimDevice(), sim_backend="physx_cpu",
                               render_device=None,
                               render_backend=render_backend_name_mapping.get(render_backend, render_backend))
        return original(sim_backend, render_backend)

    sapien_env.parse_sim_and_render_backend = parse
    try:
        yield
    finally:
        sapien_env.parse_sim_and_render_backend = original
