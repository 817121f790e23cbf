"""``LLfTCEnv``: a TorchRL environment over one scene and one goal task.

Action (two keys, both categorical): ``action``, a verb of
:mod:`~llftc_bench.sim.actions.vocabulary` (16 classes), and ``object``, the target object's
index into ``object_names`` (ignored by verbs that take none).

Observation: the state keys of :mod:`~llftc_bench.sim.state`, plus ``subgoal`` (index of
the sub-goal being worked on) and the action masks (:data:`ACTION_MASK`, :data:`OBJECT_MASK`,
see :meth:`LLfTCEnv.action_masks`). After each step the env also writes ``reward``, ``done``,
``terminated``, ``truncated``, ``success`` (the whole goal task holds in the simulator),
``fail`` (a goal object lies on the floor), ``action_success`` (the action did what it names)
and ``reason`` (why it failed, a string).

Episode end and reward are the episode contract's (:mod:`llftc_bench.sim.actions.episode`, the one
step function of this env, the gymnasium id's ``VerbWrapper`` and the trainer): terminated
when the goal task completes (success), the policy says ``Done`` (success only if the task
holds) or a goal object is dropped (``end_on_fail``, on by default); truncated after
``max_actions`` actions without termination; reward +1 for each sub-goal completed, -0.01
per action (benchmark methods here learn from the optimality cost B, not from this reward;
it is there for RL users). ``reset(contract=EpisodeContract(...))`` plays one episode under
another contract (the benchmark's episodes: ``benchmark_contract``, a drop does not end them).

Action masks, the TorchRL way: ``action_mask`` (bool, ``(16,)``) says which verbs are valid
now and ``object_mask`` (bool, ``(16, N)``) with which objects (every object for a verb that
takes none: the object is ignored). Valid is what the policies treat as applicable: the
movement verbs always; ``DropHandObject`` while something is held; an interaction verb on a
*reachable* object that has the verb in the object catalog and whose state it would change
(``applicable_verbs`` of the initial policy: Pickup with an empty gripper, Put of what is held
onto another object, Open/Close by ``is_open``, ToggleOn/Off by ``is_on``); ``Done`` never (no
policy of the benchmark takes it; the goal task ends the episode). A masked TorchRL policy reads
them from the tensordict (e.g. ``MaskedCategorical`` with ``mask_key="action_mask"``), and
:meth:`LLfTCEnv.rand_action` (what ``env.rollout(n)`` without a policy calls) samples a valid
verb, then a valid object for it. The two action specs carry no ``mask=``: the pair mask cannot
be written as two independent per-key masks, and a spec mask that changed every step would
make a ``TransformedEnv``'s ``rand_action`` refuse to delegate to this env's (it compares the
action specs of the base and the transformed env, masks included).

Documented extras beyond ``EnvBase`` (the benchmark's actors use them): reach them with
:func:`base_of` (``env.base_env`` through any ``TransformedEnv``): ``state``, ``subgoal``,
``subgoal_index``, ``complete``, ``object_names``, ``object_verbs``, ``room_bounds``,
``navgrid``, ``layout``, ``sim_env``, ``snapshot()``/``restore()`` (the lookahead of Eq. 4),
``act`` and ``step_action`` (one verb without TorchRL's bookkeeping), ``outcome`` (the last
verb's :class:`~llftc_bench.sim.actions.episode.StepOutcome`) and ``episode_over``.

Determinism: ``set_seed(s)`` then ``reset()`` uses episode seeds s, s+1, ...; ``reset(seed=k)``
uses k. ``reset(seed=k, start="lattice")`` starts a test episode: the start pose drawn over
the reachable lattice and the objects' places varied (:mod:`llftc_bench.env.start`);
the default ``start="jitter"`` is the layout's start +- its jitter (training). The same seed and actions give the same trajectory (PhysX on the CPU is
deterministic for the same inputs on the same machine).
"""
from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.envs import EnvBase

import llftc_bench.sim.scene.household  # noqa: F401  (registers the LLfTC-* ManiSkill envs)
from llftc_bench.env.navgrid import NavGrid
from llftc_bench.env.observation import Observer
from llftc_bench.env.spaces import ACTION_MASK, OBJECT_MASK, ActionMasks, env_specs, sample_valid
from llftc_bench.env.start import reset_options
from llftc_bench.sim.actions.episode import STEP_PENALTY, EpisodeContract, StepOutcome, take_step
from llftc_bench.sim.actions.vocabulary import Action
from llftc_bench.sim.goals import GoalTask, SubGoal, goal_task
from llftc_bench.sim.perception import Perception
from llftc_bench.sim.robot.drive import ActionResult
from llftc_bench.sim.robot.executor import ActionExecutor
from llftc_bench.sim.robot.undo import Snapshot
from llftc_bench.sim.scene.ids import SCENE_IDS
from llftc_bench.sim.scene.layout import SCENE_DIR, SceneLayout, load_layout


@dataclass
class EnvSnapshot:
    """A saved simulator + episode state (for simulating candidate actions, Eq. 4).

    ``state`` is the env's state TensorDict itself, not a copy: states are never changed in
    place (:mod:`~llftc_bench.sim.state`), every action reads a new one; ``outcome`` is the
    last verb's (None at the reset), so a restored episode ends where the saved one would."""

    executor: Snapshot
    subgoal: int
    steps: int
    state: TensorDict
    outcome: StepOutcome | None = None


__all__ = ["ACTION_MASK", "OBJECT_MASK", "STEP_PENALTY", "EnvSnapshot", "LLfTCEnv", "base_of"]


def make_scene(layout: SceneLayout, goal: GoalTask, render: bool) -> gym.Env:
    """The ManiSkill scene of ``layout`` with ``goal`` (it keeps the progress, its evaluate()
    reports it): a shipped scene by its registered id, any other scene file through
    ``LLfTC-Household-v0``."""
    kwargs = dict(obs_mode="state", control_mode="discrete", sim_backend="cpu", goal=goal,
                  render_backend="cpu" if render else "none", render_mode="rgb_array" if render else None)
    shipped = Path(layout.source).resolve() == SCENE_DIR / f"{layout.name}.yaml"
    env_id = SCENE_IDS.get(layout.name) if shipped else None
    if env_id is None:
        return gym.make("LLfTC-Household-v0", layout=layout, **kwargs)
    return gym.make(env_id, **kwargs)


class LLfTCEnv(EnvBase):
    """One task, a scene with a goal task, as a TorchRL ``EnvBase`` (unbatched, CPU).

    Args:
        scene: a shipped scene name (``kitchen``, ...) or the path of a scene file.
        goal: a :class:`GoalTask`, or a goal-task name / path of a JSON file under ``configs/tasks``;
            default: the scene file's ``task``.
        navigation: ``physical`` or ``teleport``; grasp: ``magic`` or ``physical``.
        max_actions: actions per episode before truncation (paper: 200).
        end_on_fail: whether a dropped goal object ends an episode
            (:class:`~llftc_bench.sim.actions.episode.EpisodeContract`; the gymnasium id's default too).
        seed: the first episode's seed.
        render: build a head camera for images (``render_backend="cpu"``); off by default.
        move_step, rotate_degrees, look_degrees, visibility_distance, interaction_distance:
            the action and perception parameters (see :class:`ActionExecutor`, :class:`Perception`).
        observe: add the observation extras of :mod:`llftc_bench.env.observation` (ranges, goal
            code, target, seen memory) to every state, for feature sets that read them; off by
            default (the states are then perception's alone).

    Attributes: ``layout`` (the scene file), ``goal`` (the :class:`GoalTask`), ``contract``
    (the default :class:`~llftc_bench.sim.actions.episode.EpisodeContract`), ``episode_contract``
    (the current episode's: ``contract`` unless its reset named another), ``sim_env``
    (the unwrapped ManiSkill env, a :class:`~llftc_bench.sim.scene.household.HouseholdScene`),
    ``gym_env`` (its gymnasium wrapper), ``executor``, ``perception``.
    """

    def __init__(self, scene: str, goal: GoalTask | str | None = None, *, navigation: str = "physical",
                 grasp: str = "magic", max_actions: int = 200, seed: int = 0, render: bool = False,
                 move_step: float = 0.25, rotate_degrees: float = 90.0, look_degrees: float = 30.0,
                 visibility_distance: float = 1.5, interaction_distance: float = 1.0, observe: bool = False,
                 end_on_fail: bool = True):
        super().__init__(device="cpu", batch_size=torch.Size([]))
        self.contract = EpisodeContract(max_actions, end_on_fail)  # validates both
        self.episode_contract = self.contract
        self.outcome: StepOutcome | None = None
        self.layout = load_layout(scene)
        self.goal = goal_task(goal if goal is not None else self.layout.default_goal)
        self.gym_env = make_scene(self.layout, self.goal, render)  # validates the goal against the scene
        self.sim_env = self.gym_env.unwrapped
        self.max_actions = max_actions
        self._next_seed = seed
        self.gym_env.reset(seed=seed)
        self.perception = Perception(self.sim_env, visibility_distance, interaction_distance)
        self.executor = ActionExecutor(self.sim_env, self.perception, navigation, grasp, move_step,
                                       rotate_degrees, look_degrees)
        self.object_names: tuple[str, ...] = self.sim_env.object_names
        self.steps = 0
        self._navgrid: NavGrid | None = None
        self.observer = Observer(self.layout, self.object_names) if observe else None
        self.state = self.perception.read()
        if self.observer is not None:
            self.state = self.observer.extend(self.state, None, self.subgoal)
        self._masks = ActionMasks(self.object_names, self.object_verbs)
        (self.observation_spec, self.action_spec, self.reward_spec,
         self.done_spec) = env_specs(len(self.object_names), len(self.goal.subgoals), observe)

    @property
    def base_env(self) -> LLfTCEnv:
        """This env: the end of a ``TransformedEnv``'s ``base_env`` chain (see :func:`base_of`)."""
        return self

    # ------------------------------------------------------------------ goal
    @property
    def subgoal(self) -> SubGoal:
        """The sub-goal being worked on (the last one once the task is complete)."""
        return self.goal.subgoals[min(self.subgoal_index, len(self.goal.subgoals) - 1)]

    @property
    def subgoal_index(self) -> int:
        """Sub-goals reached in this episode: the scene's own count
        (:meth:`~llftc_bench.sim.scene.household.HouseholdScene.record_progress`)."""
        return self.sim_env.subgoal_index

    @subgoal_index.setter
    def subgoal_index(self, index: int) -> None:
        self.sim_env.subgoal_index = index

    @property
    def complete(self) -> bool:
        return self.subgoal_index >= len(self.goal.subgoals)

    def _advance(self) -> int:
        """Advance past every sub-goal that now holds; returns how many completed."""
        before = self.subgoal_index
        return self.sim_env.record_progress() - before

    # ------------------------------------------------------------------ action masks
    def action_masks(self) -> tuple[torch.Tensor, torch.Tensor]:
        """``(action_mask, object_mask)`` of the current state (see the module docstring)."""
        return self._masks(self.state)

    def rand_action(self, tensordict: TensorDictBase | None = None) -> TensorDictBase:
        """A uniformly random valid verb, then a uniformly random valid object for it, from the
        masks in ``tensordict`` (or of the current state); torch's global generator, as TorchRL's."""
        has_mask = tensordict is not None and OBJECT_MASK in tensordict.keys()
        action = sample_valid(tensordict[OBJECT_MASK] if has_mask else self.action_masks()[1])
        if tensordict is None:
            return action
        return tensordict.update(action)

    # ------------------------------------------------------------------ TorchRL API
    def _observation(self, result: ActionResult | None) -> TensorDict:
        td = self.state.clone()
        td[ACTION_MASK], td[OBJECT_MASK] = self.action_masks()
        td["subgoal"] = torch.tensor([self.subgoal_index], dtype=torch.int64)
        td["success"] = torch.tensor([self.complete])
        td["fail"] = torch.tensor([False if result is None else self.outcome.fail])
        td["action_success"] = torch.tensor([True if result is None else result.success])
        td["reason"] = "" if result is None else result.reason
        return td

    def _reset(self, tensordict: TensorDictBase | None = None, seed: int | None = None, start: str = "jitter",
               contract: EpisodeContract | None = None, **kwargs) -> TensorDict:
        if contract is not None and not isinstance(contract, EpisodeContract):
            raise TypeError(f"contract={contract!r}: expected an llftc_bench.sim.actions.episode.EpisodeContract "
                            "(or None: the env's own)")
        if seed is None:
            seed = self._next_seed
        self._next_seed = seed + 1
        self.gym_env.reset(seed=seed, options=reset_options(start, self.layout, self.executor.move_step, seed))
        self.executor.reset()
        self._navgrid = None
        self.steps = 0  # the scene's reset zeroed subgoal_index
        self.episode_contract = self.contract if contract is None else contract
        self.outcome = None
        self._perceive(None)
        td = self._observation(None)
        td.update({"done": torch.tensor([False]), "terminated": torch.tensor([False]),
                   "truncated": torch.tensor([False])})
        return td

    def act(self, verb: Action | int, obj: int = -1) -> StepOutcome:
        """Execute one action: the episode contract's step (:func:`~llftc_bench.sim.actions.episode.take_step`,
        under ``episode_contract``), then read the new ``state``. ``step`` (TorchRL) and
        :meth:`step_action` are this; returns the outcome, also kept as ``outcome``."""
        self.steps += 1
        previous = self.state
        self.outcome = take_step(self.executor, self.sim_env, self.episode_contract, verb, obj, self.steps)
        self.state = self.perception.read()
        self._extend(previous)
        return self.outcome

    def step_action(self, verb: Action | int, obj: int = -1) -> tuple[ActionResult, int]:
        """:meth:`act` outside TorchRL's step (the trainer's fast path): returns the result and
        how many sub-goals it completed."""
        out = self.act(verb, obj)
        return out.result, out.completed

    @property
    def episode_over(self) -> bool:
        """Whether the episode has ended under its contract: the last action's terminated or
        truncated; before the first action, whether the goal task already holds."""
        return self.complete if self.outcome is None else self.outcome.done

    def _perceive(self, previous: TensorDict | None) -> None:
        """At a reset: read the state, count the sub-goals that already hold, add the extras
        (:meth:`act` reads after the step function has counted them)."""
        self.state = self.perception.read()
        self._advance()
        self._extend(previous)

    def _extend(self, previous: TensorDict | None) -> None:
        """With ``observe``, add the extras to ``state`` (of the current sub-goal; ``previous``:
        the state before, None at a reset)."""
        if self.observer is not None:
            self.state = self.observer.extend(self.state, previous, self.subgoal)

    def _step(self, tensordict: TensorDictBase) -> TensorDict:
        verb = int(tensordict["action"])
        obj = int(tensordict["object"]) if "object" in tensordict.keys() else -1
        out = self.act(verb, obj)
        td = self._observation(out.result)
        td.update({
            "reward": torch.tensor([out.reward], dtype=torch.float32),
            "done": torch.tensor([out.done]),
            "terminated": torch.tensor([out.terminated]), "truncated": torch.tensor([out.truncated]),
        })
        return td

    def _set_seed(self, seed: int | None) -> None:
        self._next_seed = 0 if seed is None else int(seed)

    # ------------------------------------------------------------------ simulation from a saved state
    def snapshot(self) -> EnvSnapshot:
        return EnvSnapshot(self.executor.snapshot(), self.subgoal_index, self.steps, self.state, self.outcome)

    def restore(self, snap: EnvSnapshot) -> None:
        self.executor.restore(snap.executor)
        self.subgoal_index, self.steps, self.state, self.outcome = snap.subgoal, snap.steps, snap.state, snap.outcome

    # ------------------------------------------------------------------ robot and backends
    @property
    def robot_pose(self) -> tuple[float, float, float]:
        """The robot's nominal base pose (x, y, yaw): the grid pose the last move reached."""
        return self.executor.nominal

    @contextmanager
    def using(self, *, navigation: str | None = None, grasp: str | None = None) -> Iterator[LLfTCEnv]:
        """Act with the named navigation / grasp backends inside a ``with`` block; the
        previous ones are back afterwards, also when the block raises (see
        :meth:`ActionExecutor.using`)."""
        with self.executor.using(navigation=navigation, grasp=grasp):
            yield self

    @property
    def room_bounds(self) -> tuple[float, float, float, float]:
        return self.layout.bounds

    @property
    def navgrid(self) -> NavGrid | None:
        """The reachable positions of this episode's lattice (None unless rotations are 90
        degrees, the only angle whose moves stay on a lattice)."""
        if self._navgrid is None and abs(self.executor.rotate - math.pi / 2) < 1e-9:
            self._navgrid = NavGrid(self.layout, self.robot_pose, self.executor.move_step)
        return self._navgrid

    @property
    def object_verbs(self) -> dict[str, tuple[Action, ...]]:
        """What each object of the scene supports (its capabilities in the object catalog), for the policies."""
        return self.sim_env.objects.object_verbs

    def close(self, *, raise_if_closed: bool = True) -> None:
        self.gym_env.close()
        super().close(raise_if_closed=raise_if_closed)


def base_of(env: EnvBase) -> LLfTCEnv:
    """The :class:`LLfTCEnv` under ``env``: ``env`` itself, or the end of its ``base_env``
    chain (a ``TransformedEnv``, nested or not). The benchmark's actors reach the documented
    extras (module docstring) through it; ``TypeError`` when ``env`` wraps no LLfTCEnv."""
    seen = env
    while getattr(seen, "base_env", seen) is not seen:
        seen = seen.base_env
    if not hasattr(seen, "action_masks") or not hasattr(seen, "snapshot"):
        raise TypeError(f"{type(env).__name__} wraps {type(seen).__name__}, not an LLfTCEnv; build the env with "
                        "llftc_bench.env.LLfTCEnv(scene, goal) and wrap that")
    return seen
