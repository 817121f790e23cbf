"""The dynamic state of a scene, read and written through SAPIEN's PhysX components directly.

:class:`PhysxState` does on the CPU what ManiSkill's ``get_state_dict`` /
``set_state_dict`` do (``ManiSkillScene.get_sim_state`` / ``set_sim_state``): for every
non-static actor of the scene's state-dict registry its pose and, if it was built dynamic,
its linear and angular velocity; for every articulation its root pose, root velocities,
``qpos`` and ``qvel``. The same SAPIEN calls with the same float32 values in the same order,
so a restore is bit for bit what ManiSkill's is, without its batched torch wrappers
(``Pose.create``, ``to_tensor``, ``hstack``, ``clone``: about 0.25 ms of the 0.3 ms a
ManiSkill snapshot took; this one takes about 20 us).

Like ManiSkill's, a captured state holds no static actor (the scene rebuilds them the same
way) and no controller state (the executor keeps its own drive targets).
"""
from __future__ import annotations

import numpy as np
import sapien

_ZERO3 = np.zeros(3, dtype=np.float32)

#: one captured state: per actor (p, q, v, w), per articulation (p, q, v, w, qpos, qvel); numpy float32
State = tuple[tuple[tuple[np.ndarray, ...], ...], tuple[tuple[np.ndarray, ...], ...]]


class PhysxState:
    """Capture and apply the dynamic state of one ManiSkill scene (``sim_env.scene``) on the CPU."""

    def __init__(self, scene):
        reg = scene.state_dict_registry
        #: (entity, rigid body component, built dynamic) of each non-static actor, registry order
        self.actors = [(a._objs[0], a._bodies[0], a.px_body_type == "dynamic")
                       for a in reg.actors.values() if a.px_body_type != "static"]
        #: (PhysX articulation, its root link component) of each articulation, registry order
        self.articulations = [(art._objs[0], art.root._objs[0]) for art in reg.articulations.values()]
        for a in [*reg.actors.values(), *reg.articulations.values()]:
            if len(a._objs) != 1:
                raise ValueError(f"{a.name!r} manages {len(a._objs)} objects: PhysxState supports one "
                                 "sub-scene (num_envs=1, sim_backend='cpu')")

    def capture(self) -> State:
        actors = []
        for entity, body, dynamic in self.actors:
            pose = entity.pose
            if dynamic:
                actors.append((pose.p, pose.q, body.linear_velocity, body.angular_velocity))
            else:
                actors.append((pose.p, pose.q, _ZERO3, _ZERO3))
        arts = []
        for art, root in self.articulations:
            pose = root.entity_pose
            arts.append((pose.p, pose.q, root.linear_velocity, root.angular_velocity, art.qpos, art.qvel))
        return tuple(actors), tuple(arts)

    def apply(self, state: State) -> None:
        actors, arts = state
        for (entity, body, dynamic), (p, q, v, w) in zip(self.actors, actors, strict=True):
            entity.pose = sapien.Pose(p, q)
            if dynamic:
                body.linear_velocity = v
                body.angular_velocity = w
        for (art, root), (p, q, v, w, qpos, qvel) in zip(self.articulations, arts, strict=True):
            root.pose = sapien.Pose(p, q)
            art.set_root_linear_velocity(v)
            art.set_root_angular_velocity(w)
            art.qpos = qpos
            art.qvel = qvel
