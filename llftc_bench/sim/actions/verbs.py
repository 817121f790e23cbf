"""The discrete verbs as a gymnasium action space over a household scene.

:class:`VerbWrapper` wraps ``gym.make("LLfTC-<Scene>-v0", ...)`` (a ManiSkill env, with its
usual wrappers) so that one ``step`` is one verb of :mod:`.vocabulary` on one object,
executed by :class:`~llftc_bench.sim.robot.executor.ActionExecutor` as the benchmark does. Its action space is
``MultiDiscrete([16, N])``: ``(verb, object index into object_names)``; the object is
ignored by verbs without one. ``step`` is the episode contract's step
(:func:`~.episode.take_step`, the same as ``LLfTCEnv``'s and the trainer's) and returns, in
ManiSkill's batched form: the scene's observation (its ``obs_mode``), the contract's reward
(sub-goals completed by the verb - 0.01), ``terminated`` (success, ``Done``, or a dropped goal
object), ``truncated`` (``max_episode_steps`` verbs, 200, the registered value, without
termination), and ``info`` = :meth:`~llftc_bench.sim.scene.household.HouseholdScene.evaluate` plus
``elapsed_steps`` (verbs so far), ``action_success`` and ``reason`` (why the verb failed, ""
if it did not). So ManiSkill's
tools see verb episodes, e.g. ``RecordEpisode(VerbWrapper(gym.make(...)), "out")`` writes
a trajectory with one step per verb and ``success``/``fail`` per step::

    import gymnasium as gym
    import llftc_bench
    from llftc_bench.sim.actions.verbs import VerbWrapper
    from llftc_bench.sim.actions.vocabulary import Action
    env = VerbWrapper(gym.make("LLfTC-Kitchen-v0", obs_mode="state", control_mode="discrete",
                               sim_backend="cpu", render_backend="none"))
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step((Action.RotateLeft, 0))
"""
from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import torch

from llftc_bench.sim.actions.episode import EpisodeContract, take_step
from llftc_bench.sim.actions.vocabulary import NUM_ACTIONS, Action
from llftc_bench.sim.perception import Perception
from llftc_bench.sim.robot.executor import ActionExecutor
from llftc_bench.sim.scene.ids import MAX_EPISODE_STEPS

__all__ = ["VerbWrapper"]


def _time_limit(env: gym.Env) -> int:
    """The verb budget of ``env``: its time-limit wrapper's ``max_episode_steps`` (ManiSkill's
    ``make`` wraps the scene in one, with the registered 200 or ``gym.make``'s
    ``max_episode_steps=``; its gymnasium ``spec`` is None), else the spec's, else 200. The
    limit counts verbs here: this wrapper never calls the wrapped ``step``."""
    seen = env
    while isinstance(seen, gym.Wrapper):
        steps = getattr(seen, "_max_episode_steps", None)
        if steps:
            return int(steps)
        seen = seen.env
    return int(getattr(getattr(env, "spec", None), "max_episode_steps", None) or MAX_EPISODE_STEPS)


class VerbWrapper(gym.Wrapper):
    """One ``step`` = one ``(verb, object)`` (module docstring).

    Args:
        env: a household scene from ``gym.make`` (single env, CPU simulation).
        navigation, grasp, move_step, rotate_degrees, look_degrees: the executor's settings
            (:class:`~llftc_bench.sim.robot.executor.ActionExecutor`); visibility_distance, interaction_distance:
            perception's (:class:`~llftc_bench.sim.perception.Perception`), defaults as ``LLfTCEnv``'s.
        end_on_fail: whether a dropped goal object ends the episode
            (:class:`~.episode.EpisodeContract`); the budget is the env spec's
            ``max_episode_steps`` (``gym.make(..., max_episode_steps=n)``).
    """

    def __init__(self, env: gym.Env, *, navigation: str = "physical", grasp: str = "magic", move_step: float = 0.25,
                 rotate_degrees: float = 90.0, look_degrees: float = 30.0, visibility_distance: float = 1.5,
                 interaction_distance: float = 1.0, end_on_fail: bool = True):
        super().__init__(env)
        scene = env.unwrapped
        if getattr(scene, "num_envs", 1) != 1:
            raise ValueError(f"VerbWrapper acts in one scene; got num_envs={scene.num_envs}: make the env with num_envs=1")
        self._settings = (visibility_distance, interaction_distance, navigation, grasp, move_step, rotate_degrees,
                          look_degrees)
        self.executor: ActionExecutor | None = None
        self.perception: Perception | None = None
        n = len(scene.object_names)
        self.action_space = gym.spaces.MultiDiscrete([NUM_ACTIONS, n])
        self.single_action_space = self.action_space  # what ManiSkill's wrappers (RecordEpisode) ask for
        self.max_episode_steps = _time_limit(env)
        #: when an episode ends and what a verb earns (:mod:`.episode`)
        self.contract = EpisodeContract(self.max_episode_steps, end_on_fail)
        self.verbs = 0

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[Any, dict]:
        obs, info = self.env.reset(seed=seed, options=options)
        scene = self.env.unwrapped
        if self.executor is None:  # built after the first reset, as LLfTCEnv does
            vis, reach, nav, grasp, step, rot, look = self._settings
            self.perception = Perception(scene, vis, reach)
            self.executor = ActionExecutor(scene, self.perception, nav, grasp, step, rot, look)
        self.executor.reset()
        self.verbs = 0
        return obs, info

    def step(self, action) -> tuple[Any, torch.Tensor, torch.Tensor, torch.Tensor, dict]:
        if self.executor is None:
            raise RuntimeError("VerbWrapper.step before reset(): call env.reset(seed=...) first")
        a = np.asarray(action.cpu() if isinstance(action, torch.Tensor) else action).reshape(-1)
        if a.size != 2 or not 0 <= int(a[0]) < NUM_ACTIONS:
            raise ValueError(f"action {action!r}: expected (verb, object) with verb in [0, {NUM_ACTIONS}) "
                             f"(llftc_bench.sim.actions.vocabulary.Action) and an object index")
        self.verbs += 1
        scene = self.env.unwrapped
        out = take_step(self.executor, scene, self.contract, Action(int(a[0])), int(a[1]), self.verbs)
        info = scene.evaluate()  # the same success and fail as out's (both from .goals)
        info.update(elapsed_steps=torch.tensor([self.verbs]), action_success=torch.tensor([out.result.success]),
                    reason=out.result.reason)
        obs = scene.get_obs(info)
        return (obs, torch.tensor([out.reward], dtype=torch.float32), torch.tensor([out.terminated]),
                torch.tensor([out.truncated]), info)
