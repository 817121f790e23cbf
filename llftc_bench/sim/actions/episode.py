"""The episode contract: what one verb step returns and when an episode ends.

Every verb episode of the benchmark steps through :func:`take_step`: the gymnasium id
(:class:`~llftc_bench.sim.actions.verbs.VerbWrapper`), the TorchRL env
(``llftc_bench.env.llftc_env.LLfTCEnv``: ``step``, ``step_action``, ``act``) and the
trainer's episodes (``llftc_bench.agents.rollout.run_episode``, through ``LLfTCEnv``). So the
same seed and the same actions give the same episode, whichever API drives the scene.

One step executes one ``(verb, object)``, counts it, records the sub-goals it completed
(:meth:`~llftc_bench.sim.scene.household.HouseholdScene.record_progress`) and judges the episode
(:meth:`EpisodeContract.judge`):

- ``success``: every sub-goal of the goal task holds, in order (:func:`~llftc_bench.sim.goals.advance`);
- ``fail``: a pickable object of the goal task lies on the floor, not held, before success
  (:func:`~llftc_bench.sim.goals.dropped`; ManiSkill's ``info["fail"]``);
- ``terminated`` = ``success``, or the verb was ``Done`` (success only if the task holds),
  or ``fail`` while :attr:`EpisodeContract.end_on_fail`;
- ``truncated`` = not terminated and ``max_actions`` verbs taken (a goal reached with the
  last verb is a success, not a time-out);
- ``reward`` = sub-goals completed by this verb - :data:`STEP_PENALTY`.

Every verb counts toward ``max_actions``, a failed one (blocked, impossible) as well.

The contract's one option, ``end_on_fail``: on (the default, what a gymnasium or TorchRL
user gets) a drop ends the episode, as a ManiSkill task's ``fail`` does. The benchmark's
own episodes (:func:`benchmark_contract`) keep going after a drop until the budget: the
paper counts an episode's executed actions up to its budget of 200, and the committed
results were measured so (ending at the drop would shorten failed episodes and change the
scene's PhysX history before the next one).
"""
from __future__ import annotations

from dataclasses import dataclass

from llftc_bench.sim.actions.vocabulary import Action
from llftc_bench.sim.goals import dropped
from llftc_bench.sim.robot.drive import ActionResult
from llftc_bench.sim.scene.ids import MAX_EPISODE_STEPS

__all__ = ["STEP_PENALTY", "EpisodeContract", "StepOutcome", "benchmark_contract", "take_step"]

#: the reward's cost of one verb: a shorter episode to the same sub-goals earns more (the
#: benchmark's methods learn from the optimality cost B, not from the reward; it is there
#: for RL users)
STEP_PENALTY = 0.01


@dataclass(frozen=True)
class StepOutcome:
    """What one verb did to the episode (module docstring): the executor's ``result``, the
    sub-goals it ``completed``, ``success`` and ``fail`` after it, and the contract's
    ``reward``, ``terminated`` and ``truncated``."""

    result: ActionResult
    completed: int
    success: bool
    fail: bool
    reward: float
    terminated: bool
    truncated: bool

    @property
    def done(self) -> bool:
        """Whether the episode ended with this verb (terminated or truncated)."""
        return self.terminated or self.truncated


@dataclass(frozen=True)
class EpisodeContract:
    """When a verb episode ends and what each verb earns (module docstring).

    Args:
        max_actions: verbs per episode before truncation (paper: 200, the scenes'
            registered ``max_episode_steps``).
        end_on_fail: whether a dropped goal object ends the episode (terminated, not a
            success); off for the benchmark's own episodes (:func:`benchmark_contract`).
    """

    max_actions: int = MAX_EPISODE_STEPS
    end_on_fail: bool = True

    def __post_init__(self) -> None:
        if isinstance(self.max_actions, bool) or not isinstance(self.max_actions, int) or self.max_actions < 1:
            raise ValueError(f"max_actions={self.max_actions!r}: expected a positive whole number of verbs per "
                             f"episode (paper: {MAX_EPISODE_STEPS})")
        if not isinstance(self.end_on_fail, bool):
            raise ValueError(f"end_on_fail={self.end_on_fail!r}: expected True (a drop ends the episode) or False "
                             "(the benchmark's episodes: keep going to the budget)")

    def judge(self, verb: Action, completed: int, success: bool, fail: bool, steps: int) -> tuple[float, bool, bool]:
        """``(reward, terminated, truncated)`` of the ``steps``-th verb of an episode, ``verb``,
        which completed ``completed`` sub-goals and left the task at ``success`` / ``fail``."""
        terminated = success or verb is Action.Done or (fail and self.end_on_fail)
        truncated = not terminated and steps >= self.max_actions
        return completed - STEP_PENALTY, terminated, truncated


def benchmark_contract(max_actions: int) -> EpisodeContract:
    """The contract of the benchmark's own episodes (training and test): ``max_actions`` verbs,
    and a drop does not end the episode (module docstring: the paper's counting)."""
    return EpisodeContract(max_actions, end_on_fail=False)


def take_step(executor, scene, contract: EpisodeContract, verb: Action | int, obj: int, steps: int) -> StepOutcome:
    """Execute ``(verb, obj)`` with ``executor`` in ``scene`` (a
    :class:`~llftc_bench.sim.scene.household.HouseholdScene`) as the ``steps``-th verb of the
    episode, record the sub-goals it completed, and judge it by ``contract``. Reads the scene
    and changes nothing but what the verb and the progress change."""
    verb = Action(int(verb))
    result = executor.execute(verb, int(obj))
    before = scene.subgoal_index
    index = scene.record_progress()
    success = index >= len(scene.goal.subgoals)
    fail = not success and dropped(scene.goal, scene)
    reward, terminated, truncated = contract.judge(verb, index - before, success, fail, steps)
    return StepOutcome(result, index - before, success, fail, reward, terminated, truncated)
