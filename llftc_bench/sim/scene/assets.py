"""The primitives a household scene is built from, with their sizes (no downloaded assets).

Furniture is static boxes (a kind with ``legs`` gets a top on four legs, the others one
solid block), the fridge an articulation with a revolute door and a shelf, the light
switch a static plate, a pickable object a dynamic sphere or cylinder (its kind's shape
in :mod:`.catalog`). The floor rectangles of everything static, for planning on the floor
without a simulator, are :func:`llftc_bench.sim.scene.layout.footprints` (no SAPIEN import).
"""
from __future__ import annotations

import numpy as np
import sapien
from mani_skill.utils.building import actors

from llftc_bench.sim.scene.catalog import FRIDGE, FURNITURE_KINDS, LIGHT_SWITCH, PickableKind
from llftc_bench.sim.scene.layout import FRIDGE_D, FRIDGE_H, FRIDGE_SHELF, FRIDGE_W, Furniture, SceneLayout

DOOR_OPEN_ANGLE = 1.57  # rad, where OpenObject leaves the door; it counts as open above DOOR_OPEN_ABOVE
DOOR_OPEN_ABOVE = 1.0  # rad
#: the fridge handle, in the door link's frame (the reference point of the fridge)
HANDLE_IN_DOOR = sapien.Pose([0.05, -0.64, 0.1])
SPHERE_R = 0.035
CYLINDER_R, CYLINDER_HALF_H = 0.035, 0.05
WALL_T, WALL_H = 0.1, 2.5
SWITCH_HEIGHT = 1.1
#: a lying cylinder's axis (x) turned to world z
UPRIGHT_CYLINDER = [0.7071068, 0, 0.7071068, 0]


def yaw_quat(yaw: float) -> list[float]:
    return [float(np.cos(yaw / 2)), 0.0, 0.0, float(np.sin(yaw / 2))]


def rot2(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s], [s, c]])


def half_height(kind: PickableKind) -> float:
    """Height of a pickable object's centre above the surface it stands on."""
    return SPHERE_R if kind.shape == "sphere" else CYLINDER_HALF_H


def upright(kind: PickableKind) -> list[float]:
    """The quaternion of a pickable object standing upright."""
    return [1.0, 0, 0, 0] if kind.shape == "sphere" else UPRIGHT_CYLINDER


def build_furniture(sapien_scene, f: Furniture):
    b = sapien_scene.create_actor_builder()
    mat = sapien.render.RenderMaterial(base_color=[0.55, 0.4, 0.25, 1])
    hx, hy = f.half_size
    if FURNITURE_KINDS[f.kind].legs:
        top_t = 0.02
        b.add_box_collision(sapien.Pose([0, 0, f.height - top_t]), [hx, hy, top_t])
        b.add_box_visual(sapien.Pose([0, 0, f.height - top_t]), [hx, hy, top_t], material=mat)
        lh = (f.height - 2 * top_t) / 2
        for sx in (-1, 1):
            for sy in (-1, 1):
                p = [sx * (hx - 0.04), sy * (hy - 0.04), lh]
                b.add_box_collision(sapien.Pose(p), [0.025, 0.025, lh])
                b.add_box_visual(sapien.Pose(p), [0.025, 0.025, lh], material=mat)
    else:  # one solid block
        b.add_box_collision(sapien.Pose([0, 0, f.height / 2]), [hx, hy, f.height / 2])
        b.add_box_visual(sapien.Pose([0, 0, f.height / 2]), [hx, hy, f.height / 2], material=mat)
    b.initial_pose = sapien.Pose(p=[f.center[0], f.center[1], 0], q=yaw_quat(f.yaw))
    return b.build_static(name=f.name)


def build_fridge(sapien_scene, layout: SceneLayout):
    """Fixed-base articulation: body (5 panels + shelf) and a revolute door.
    Local frame: front faces +x, hinge on the +y side, the door opens outward (q > 0)."""
    ab = sapien_scene.create_articulation_builder()
    ab.initial_pose = sapien.Pose(p=[*layout.fridge_center, 0], q=yaw_quat(layout.fridge_yaw))
    W, D, H, t = FRIDGE_W, FRIDGE_D, FRIDGE_H, 0.03
    white = sapien.render.RenderMaterial(base_color=[0.9, 0.9, 0.95, 1])
    body = ab.create_link_builder()
    body.set_name("fridge_body")
    panels = [([-D / 2 + t / 2, 0, H / 2], [t / 2, W / 2, H / 2]),  # back
              ([0, W / 2 - t / 2, H / 2], [D / 2, t / 2, H / 2]),  # +y side
              ([0, -W / 2 + t / 2, H / 2], [D / 2, t / 2, H / 2]),  # -y side
              ([0, 0, H - t / 2], [D / 2, W / 2, t / 2]),  # top
              ([0, 0, 0.05], [D / 2, W / 2, 0.05]),  # plinth
              ([0, 0, FRIDGE_SHELF - t / 2], [D / 2 - t, W / 2 - t, t / 2])]  # shelf
    for p, hs in panels:
        body.add_box_collision(sapien.Pose(p), hs)
        body.add_box_visual(sapien.Pose(p), hs, material=white)
    door = ab.create_link_builder(body)
    door.set_name("fridge_door")
    qx2z = [0.7071068, 0, -0.7071068, 0]  # joint x-axis -> world z
    door.set_joint_name("fridge_door_joint")
    door.set_joint_properties(
        "revolute", limits=[[0.0, 1.9]],
        pose_in_parent=sapien.Pose([D / 2 + 0.02, W / 2, H / 2], qx2z),
        pose_in_child=sapien.Pose([0, 0, 0], qx2z), friction=0.0, damping=1.0)
    door.add_box_collision(sapien.Pose([0, -W / 2, 0]), [0.02, W / 2, H / 2])
    door.add_box_visual(sapien.Pose([0, -W / 2, 0]), [0.02, W / 2, H / 2], material=white)
    door.add_box_collision(sapien.Pose([0.05, -W + 0.06, 0.1]), [0.02, 0.015, 0.12])  # the handle
    door.add_box_visual(sapien.Pose([0.05, -W + 0.06, 0.1]), [0.02, 0.015, 0.12])
    return ab.build(name=FRIDGE, fix_root_link=True)


def build_light_switch(sapien_scene, layout: SceneLayout):
    c, s = np.cos(layout.switch_yaw), np.sin(layout.switch_yaw)
    sx, sy = layout.switch_position
    return actors.build_box(
        sapien_scene, half_sizes=[0.01, 0.04, 0.06], color=[1, 1, 0.3, 1], name=LIGHT_SWITCH,
        body_type="static",
        initial_pose=sapien.Pose(p=[sx + 0.01 * c, sy + 0.01 * s, SWITCH_HEIGHT], q=yaw_quat(layout.switch_yaw)))


def build_pickable(sapien_scene, kind: PickableKind, name: str):
    """A dynamic sphere or cylinder, parked above the room until the episode places it."""
    if kind.shape == "sphere":
        obj = actors.build_sphere(sapien_scene, radius=SPHERE_R, color=list(kind.color), name=name,
                                  initial_pose=sapien.Pose(p=[0, 0, 5]))
        obj.angular_damping = 2.0  # no rolling friction in PhysX: damp the sphere or it rolls away
        obj.linear_damping = 0.5  # (ManiSkill's Actor setters: every body of the struct)
        return obj
    return actors.build_cylinder(sapien_scene, radius=CYLINDER_R, half_length=CYLINDER_HALF_H,
                                 color=list(kind.color), name=name, initial_pose=sapien.Pose(p=[1, 0, 5]))
