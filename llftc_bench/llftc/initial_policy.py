"""The initial policy pi (paper section 3.3 "Initial Policy"): exploration with one heuristic.

Four policies share one interface, ``reset(state, room_bounds)`` at the start of an
episode and ``act(state, subgoal, object_names, last_success, rng) -> (verb, object_index)``
per step (``object_index`` -1 for verbs without an object):

- :class:`RRTPolicy`, the paper's text (section 3.3: "a simple RRT with one heuristic"),
  the benchmark's default: RRT-style sample-and-steer exploration.
- :class:`PaperRRTPolicy` (``rrt_paper``): the RRT with the paper's one heuristic only (no goal seek).
- :class:`FocusedRRTPolicy` (``rrt_focused``): the RRT with few random interactions and no
  head tilts, the suites' pi.
- :class:`RandomPolicy`, the paper's public code (the authors' released implementation of
  pi): a uniform random walk.

All four follow the paper's heuristic: if the current sub-goal's target is reachable,
do the sub-goal's verb on it. None emits Done or DropHandObject (irreversible, B = +inf
unless completing the goal, and no sub-goal status is reached by them). Multi-step
prerequisites (open the fridge before taking the apple) are not pi's job: the caller passes
the current sub-goal and advances it.

``last_success`` is the outcome of the choice this policy returned last (the trainer
re-asks pi after a failed action, "discard and pick another", section 3.4). So that a
re-ask never loops on a deterministic failing choice, the policies skip the goal action
right after it failed, and :class:`RRTPolicy` never returns the failed (verb, object)
again on the next call; :class:`RandomPolicy`'s other draws are random (each repeats
with probability at most 1/4).

``room_bounds`` is ``(x_min, y_min, x_max, y_max)`` in metres, world frame (the frame
of ``agent_pos``); ``heading`` is the base yaw, 0 = +x, counter-clockwise positive, so
RotateLeft increases it.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Collection, Mapping, Sequence

import numpy as np
from tensordict import TensorDictBase

from llftc_bench.env.navgrid import NavGrid
from llftc_bench.sim import state as S
from llftc_bench.sim.actions.vocabulary import NAVIGATION, Action
from llftc_bench.sim.goals import SubGoal
from llftc_bench.sim.scene.catalog import SWITCHED

Choice = tuple[Action, int]
RoomBounds = tuple[float, float, float, float]


def _check_bounds(room_bounds: Sequence[float]) -> RoomBounds:
    b = tuple(float(v) for v in np.asarray(room_bounds, dtype=float).reshape(-1))
    if len(b) != 4 or not (b[0] < b[2] and b[1] < b[3]):
        raise ValueError(f"room_bounds must be (x_min, y_min, x_max, y_max) with min < max, got {room_bounds!r}")
    return b  # type: ignore[return-value]


def applicable_verbs(state: TensorDictBase, i: int) -> list[Action]:
    """Interactive verbs consistent with ``state`` for object ``i``, in vocabulary order.

    Pickup if the gripper is empty, Put if it holds another object; for each two-valued
    capability of the object catalog (``catalog.SWITCHED``: Open/Close by ``is_open``,
    ToggleOn/ToggleOff by ``is_on``) the verb that changes the flag. The state has no
    capability flags, so every object is offered OpenObject too; the simulator refuses it
    where the object cannot open and the trainer re-asks. Pass ``object_verbs`` to the
    policies to restrict by capability.
    """
    held = state[S.HELD]
    verbs = [Action.PutObject] if bool(held.any()) and not bool(held[i]) else []
    if not bool(held.any()):
        verbs.insert(0, Action.PickupObject)
    for flag, set_verb, clear_verb in SWITCHED.values():
        verbs.append(clear_verb if bool(state[flag][i]) else set_verb)
    return sorted(verbs)


class _InitialPolicy:
    """The shared part: the goal heuristic, random interactions and the last choice."""

    def __init__(self, object_verbs: Mapping[str, Collection[Action]] | None = None):
        # name -> verbs the object supports (capabilities); None = every state-consistent verb
        self.object_verbs = object_verbs
        self._last: Choice | None = None
        self.room_bounds: RoomBounds | None = None

    def reset(self, state: TensorDictBase, room_bounds: Sequence[float], *, grid: NavGrid | None = None,
              object_verbs: Mapping[str, Collection[Action]] | None = None) -> None:
        """Start an episode in ``state``, in a room of ``room_bounds`` (x_min, y_min, x_max, y_max).

        ``grid``: the room's reachable positions (used by :class:`RRTPolicy`); ``object_verbs``:
        the scene's object capabilities, replacing the constructor's.
        """
        self.room_bounds = _check_bounds(room_bounds)
        self._last = None
        if object_verbs is not None:
            self.object_verbs = object_verbs

    def _emit(self, choice: Choice) -> Choice:
        self._last = (Action(choice[0]), int(choice[1]))
        return self._last

    def _failed(self, last_success: bool) -> Choice | None:
        """The choice that just failed, or None."""
        return None if last_success else self._last

    @staticmethod
    def _goal_choice(state: TensorDictBase, subgoal: SubGoal, object_names: tuple[str, ...]) -> Choice | None:
        """The paper's heuristic: the sub-goal's verb on its target, if the target is reachable."""
        try:
            i = object_names.index(subgoal.target)
        except ValueError:
            raise ValueError(f"sub-goal {subgoal.describe()} targets {subgoal.target!r}, not in object_names "
                             f"{list(object_names)}; validate the task against the scene") from None
        return (subgoal.verb, i) if bool(state[S.REACHABLE][i]) else None

    def _interactions(self, state: TensorDictBase, object_names: tuple[str, ...]) -> dict[int, list[Action]]:
        """Reachable object index -> its applicable verbs (objects with none left out)."""
        out = {}
        for i in np.flatnonzero(state[S.REACHABLE].numpy()):
            verbs = applicable_verbs(state, int(i))
            if self.object_verbs is not None:
                allowed = self.object_verbs.get(object_names[int(i)], ())
                verbs = [v for v in verbs if v in allowed]
            if verbs:
                out[int(i)] = verbs
        return out

    @staticmethod
    def _random_interaction(options: dict[int, list[Action]], rng: np.random.Generator) -> Choice:
        """A random reachable object (uniform), then one of its verbs (uniform)."""
        objs = sorted(options)
        i = objs[int(rng.integers(len(objs)))]
        verbs = options[i]
        return verbs[int(rng.integers(len(verbs)))], i


class RandomPolicy(_InitialPolicy):
    """pi as the paper's public code has it: a random walk, no tree.

    Goal target reachable -> the goal action. Otherwise draw ``k`` uniformly from
    {0, 1}, or {0, 1, 2} if some reachable object has an applicable verb:
    0 = MoveAhead or MoveBack (50/50), 1 = RotateLeft or RotateRight (50/50),
    2 = a random applicable verb on a random reachable object (see ``_random_interaction``).
    So without a reachable object each of the four moves has probability 1/4; with one,
    each move has 1/6 and the interactions together 1/3.

    Departure from the code: right after the goal action failed, the heuristic is skipped
    for one call (the code would repeat it forever).
    """

    def act(self, state: TensorDictBase, subgoal: SubGoal, object_names: tuple[str, ...],
            last_success: bool, rng: np.random.Generator) -> Choice:
        """(verb, object_index) for ``state``; ``object_index`` is -1 for moves."""
        goal = self._goal_choice(state, subgoal, object_names)
        if goal is not None and goal != self._failed(last_success):
            return self._emit(goal)
        options = self._interactions(state, object_names)
        k = int(rng.integers(3 if options else 2))
        if k == 0:
            return self._emit((Action.MoveAhead if rng.random() < 0.5 else Action.MoveBack, -1))
        if k == 1:
            return self._emit((Action.RotateLeft if rng.random() < 0.5 else Action.RotateRight, -1))
        return self._emit(self._random_interaction(options, rng))


class RRTPolicy(_InitialPolicy):
    """pi as the paper's text has it (section 3.3): "a simple RRT with one heuristic".

    Per call, in order:

    1. Goal heuristic: the target of ``subgoal`` is reachable -> its verb on it.
    2. With a reachable-positions ``grid`` (:class:`~llftc_bench.env.navgrid.NavGrid`, given
       to :meth:`reset`; the paper's AI2-THOR has the same API) and ``goal_seek``: the
       paper's second heuristic, "moving towards the goal object if visible", which the
       paper dropped because the agent got stuck in collision avoidance; a lattice path
       avoids that (see :meth:`_seek`).
    3. With probability ``p_interact`` (default 1/3, the share the paper's code gives
       interactions when something is reachable), if some reachable object has an
       applicable verb: a random one on a random reachable object (the paper: "randomly
       choose to move, rotate, or interact with any reachable object"); else with
       probability ``p_look`` (default 0.05): LookUp or LookDown (50/50).
    4. Sample-and-steer (the RRT's extend step). With a grid: sample a reachable lattice
       point not yet visited this episode (the RRT's bias towards unexplored space) and
       follow the shortest lattice path to it, rotating to face the next point, then
       MoveAhead; a blocked move removes that lattice edge and replans. Without a grid: a
       target point sampled uniformly in the room bounds (through ``is_free(x, y)`` when
       given, at least ``goal_radius`` away), steered to by rotating until the bearing is
       within ``heading_tolerance`` (pi/4) and moving ahead; resampled when reached, after
       ``max_steps_per_target`` (40) steps, or when a move failed.

    Departures: no tree is stored, since the robot cannot jump to the tree's nearest node;
    each sample is steered from the current pose. After a failed action the next call
    never returns the same (verb, object).
    """

    def __init__(self, *, is_free: Callable[[float, float], bool] | None = None,
                 heading_tolerance: float = math.pi / 4, goal_radius: float = 0.3,
                 max_steps_per_target: int = 40, p_interact: float = 1 / 3, p_look: float = 0.05,
                 max_samples: int = 1000, max_resamples: int = 20,
                 object_verbs: Mapping[str, Collection[Action]] | None = None, goal_seek: bool = True):
        super().__init__(object_verbs)
        self.goal_seek = goal_seek
        for name, p in (("p_interact", p_interact), ("p_look", p_look)):
            if not 0.0 <= p <= 1.0:
                raise ValueError(f"RRTPolicy: {name}={p} is not a probability in [0, 1]")
        if not 0.0 < heading_tolerance < math.pi:
            raise ValueError(f"RRTPolicy: heading_tolerance={heading_tolerance} must be in (0, pi) radians")
        self.is_free = is_free
        self.heading_tolerance = heading_tolerance
        self.goal_radius = goal_radius
        self.max_steps_per_target = max_steps_per_target
        self.p_interact = p_interact
        self.p_look = p_look
        self.max_samples = max_samples
        self.max_resamples = max_resamples
        self.target: tuple[float, float] | None = None
        self._steps_on_target = 0

    def reset(self, state: TensorDictBase, room_bounds: Sequence[float], *, grid: NavGrid | None = None,
              object_verbs: Mapping[str, Collection[Action]] | None = None) -> None:
        super().reset(state, room_bounds, grid=grid, object_verbs=object_verbs)
        self.target = None
        self._steps_on_target = 0
        self.grid = grid
        self._path: list = []
        self._move_from = None
        self._seek_cell = None
        self._seek_done: set = set()
        self._visited: set = set()
        self._seen: dict = {}

    def _seek(self, state: TensorDictBase, subgoal: SubGoal, object_names: tuple[str, ...],
              rng: np.random.Generator) -> Choice | None:
        """The paper's second heuristic ("moving towards the goal object if visible", which it
        could not make work for collision avoidance; the lattice path solves that): when the
        target is visible but not reachable, go to the free lattice point nearest to it and
        face it. The robot remembers where it last saw the target, so turning away on the
        way does not end the approach. Each approach point is tried once per episode."""
        i = object_names.index(subgoal.target)
        if bool(state[S.VISIBLE][i]):
            self._seen[subgoal.target] = tuple(float(v) for v in state[S.OBJECT_POS][i][:2])
        if subgoal.target not in self._seen or bool(state[S.REACHABLE][i]):
            return None
        g = self.grid
        ox, oy = self._seen[subgoal.target]
        x, y = (float(v) for v in state[S.AGENT_POS][:2])
        cur = g.cell_of(x, y)
        if self._seek_cell is None or self._seek_cell in self._seek_done:
            options = sorted((c for c in g.free if c not in self._seek_done),
                             key=lambda c: (math.dist(g.world(c), (ox, oy)), c))
            self._seek_cell = next((c for c in options[:8] if c == cur or g.path(cur, c)), None)
            if self._seek_cell is None:
                return None
        if cur != self._seek_cell:
            path = g.path(cur, self._seek_cell)
            if not path:
                self._seek_done.add(self._seek_cell)
                self._seek_cell = None
                return None
            self._path = path
            return self._steer_grid(state, rng)
        rel = math.remainder(math.atan2(oy - y, ox - x) - float(state[S.HEADING][0]), 2 * math.pi)
        if abs(rel) <= self.heading_tolerance:  # there and facing it, yet not reachable: give up on this point
            self._seek_done.add(self._seek_cell)
            self._seek_cell = None
            return None
        return (Action.RotateLeft if rel > 0 else Action.RotateRight), -1

    def _steer_grid(self, state: TensorDictBase, rng: np.random.Generator) -> Choice:
        """Sample a reachable lattice point, follow the shortest lattice path to it (rotate
        to face the next point, then MoveAhead); a blocked move marks that edge and replans."""
        g = self.grid
        x, y = (float(v) for v in state[S.AGENT_POS][:2])
        cur = g.cell_of(x, y)
        self._visited.add(cur)
        while self._path and self._path[0] == cur:
            self._path.pop(0)
        if not self._path or self._steps_on_target >= self.max_steps_per_target:
            self._path, self._steps_on_target = [], 0
            unvisited = sorted(g.free - self._visited)  # RRT's bias towards unexplored space
            for _ in range(self.max_resamples):
                goal = unvisited[int(rng.integers(len(unvisited)))] if unvisited else g.sample(rng)
                path = g.path(cur, goal) if goal != cur else None
                if path:
                    self._path = path
                    break
            if not self._path:
                return (Action.RotateLeft if rng.random() < 0.5 else Action.RotateRight), -1
        self._steps_on_target += 1
        nxt = self._path[0]
        tx, ty = g.world(nxt)
        rel = math.remainder(math.atan2(ty - y, tx - x) - float(state[S.HEADING][0]), 2 * math.pi)
        if abs(rel) <= self.heading_tolerance:
            self._move_from = (cur, nxt)
            return Action.MoveAhead, -1
        return (Action.RotateLeft if rel > 0 else Action.RotateRight), -1

    def _sample_target(self, x: float, y: float, rng: np.random.Generator) -> tuple[float, float]:
        x0, y0, x1, y1 = self.room_bounds
        for _ in range(self.max_samples):
            tx, ty = float(rng.uniform(x0, x1)), float(rng.uniform(y0, y1))
            if math.hypot(tx - x, ty - y) < self.goal_radius:
                continue
            if self.is_free is None or self.is_free(tx, ty):
                return tx, ty
        raise ValueError(f"RRTPolicy: no free target point in {self.max_samples} uniform samples in room_bounds "
                         f"{self.room_bounds} at least {self.goal_radius} m from the robot; check that is_free uses "
                         "world-frame metres and that the room has free space")

    def _steer(self, state: TensorDictBase, rng: np.random.Generator) -> Choice:
        x, y = (float(v) for v in state[S.AGENT_POS][:2])
        if (self.target is None or math.hypot(self.target[0] - x, self.target[1] - y) < self.goal_radius
                or self._steps_on_target >= self.max_steps_per_target):
            self.target = self._sample_target(x, y, rng)
            self._steps_on_target = 0
        self._steps_on_target += 1
        bearing = math.atan2(self.target[1] - y, self.target[0] - x)
        rel = math.remainder(bearing - float(state[S.HEADING][0]), 2 * math.pi)  # in [-pi, pi]
        if abs(rel) <= self.heading_tolerance:
            return Action.MoveAhead, -1
        return (Action.RotateLeft if rel > 0 else Action.RotateRight), -1

    def act(self, state: TensorDictBase, subgoal: SubGoal, object_names: tuple[str, ...],
            last_success: bool, rng: np.random.Generator) -> Choice:
        """(verb, object_index) for ``state``; ``object_index`` is -1 for moves."""
        if self.room_bounds is None:
            raise RuntimeError("RRTPolicy.act before reset(state, room_bounds); call reset at the start of each episode")
        failed = self._failed(last_success)
        if self.grid is not None and self._move_from is not None and failed is not None:
            self.grid.block(*self._move_from)  # the MoveAhead along this lattice edge was blocked
            self._path = []
        self._move_from = None
        goal = self._goal_choice(state, subgoal, object_names)
        if goal is not None and goal != failed:
            return self._emit(goal)
        if failed is not None and failed[0] in NAVIGATION:
            self.target = None  # blocked: resample
        if self.grid is not None and self.goal_seek:
            seek = self._seek(state, subgoal, object_names, rng)
            if seek is not None and seek != failed:
                return self._emit(seek)
        options = self._interactions(state, object_names)
        if options and rng.random() < self.p_interact:
            choice = self._random_interaction(options, rng)
        elif rng.random() < self.p_look:
            choice = (Action.LookUp if rng.random() < 0.5 else Action.LookDown), -1
        elif self.grid is not None:
            return self._emit(self._steer_grid(state, rng))
        else:
            choice = self._steer(state, rng)
        for _ in range(self.max_resamples):
            if choice != failed:
                break
            self.target = None
            choice = self._steer(state, rng)
        if choice == failed:
            others = sorted(v for v in NAVIGATION if v != failed[0])
            choice = others[int(rng.integers(len(others)))], -1
        return self._emit(choice)


class PaperRRTPolicy(RRTPolicy):
    """:class:`RRTPolicy` with the paper's one heuristic only (section 3.3: act on the goal
    object when it is reachable): ``goal_seek`` is off, since the paper dropped its second
    heuristic (moving towards the visible goal object). The ``paper`` suite's pi."""

    def __init__(self, **kwargs):
        kwargs.setdefault("goal_seek", False)
        super().__init__(**kwargs)


class FocusedRRTPolicy(RRTPolicy):
    """:class:`RRTPolicy` (goal seek on) that rarely interacts at random (``p_interact`` 0.05)
    and never tilts its head (``p_look`` 0): the suites' pi (docs/suites.md). A random
    PickUp of the wrong object is a dead end (pi never drops it), a random ToggleOff or Close
    undoes a sub-goal's prerequisite, and a tilted head loses objects on tables from view;
    on multi-step tasks from lattice starts these made most training episodes fail
    (``benchmarks/pi_success.py``)."""

    def __init__(self, **kwargs):
        kwargs.setdefault("p_interact", 0.05)
        kwargs.setdefault("p_look", 0.0)
        super().__init__(**kwargs)
