"""A breadth-first oracle planner over the discrete actions.

For each sub-goal in turn it searches the robot's poses (the teleport backend, asked for
with :meth:`LLfTCEnv.using`, from a saved simulator state) for the shortest sequence of navigation actions after which the
sub-goal's verb succeeds on its target and completes the sub-goal, then executes that
verb. The result is a scripted plan: a list of ``(verb, object_index)`` that, replayed
from the same reset, completes the task. It is used by the tests (scripted plans in
every scene with both backends) and as the shortest-plan reference of a scene.
"""
from __future__ import annotations

import math
from collections import deque

from llftc_bench.env.llftc_env import LLfTCEnv
from llftc_bench.sim.actions.vocabulary import Action

SEARCH_ACTIONS = (Action.MoveAhead, Action.RotateLeft, Action.RotateRight, Action.MoveBack,
                  Action.MoveLeft, Action.MoveRight)

Plan = list[tuple[Action, int]]


def _key(env: LLfTCEnv) -> tuple[int, int, int]:
    x, y, yaw = env.robot_pose
    return round(x / 0.05), round(y / 0.05), round(math.degrees(yaw) / 5) % 72


class PlanningError(RuntimeError):
    """No plan within the node budget."""


def plan_task(env: LLfTCEnv, max_nodes: int = 5000) -> Plan:
    """A plan completing ``env``'s goal task from its current state.

    The env is left in the state its plan reaches, executed with the env's own
    navigation backend (the search itself always uses ``teleport``).
    """
    plan: Plan = []
    while not env.complete:
        goal = env.subgoal
        target = env.object_names.index(goal.target)
        container = _closed_container_of(env, goal.object)
        if container is not None:  # a prerequisite the goal task does not name: open it
            stage = _search(env, Action.OpenObject, env.object_names.index(container), max_nodes,
                            done=lambda c=container: env.sim_env.is_open(c))
        else:
            stage = _search(env, goal.verb, target, max_nodes)
        if stage is None:
            raise PlanningError(f"no plan for {goal.describe()} in {env.layout.name} within {max_nodes} nodes")
        for verb, obj in stage:
            result, _ = env.step_action(verb, obj)
            if not result.success:
                raise PlanningError(f"replay of {verb.name} failed in {env.layout.name}: {result.reason}")
        plan += stage
    return plan


def _closed_container_of(env: LLfTCEnv, obj: str) -> str | None:
    """The closed openable receptacle that ``obj`` (pickable, not held) lies in, or None."""
    sim = env.sim_env
    if obj not in sim.pickables or sim.held == obj:
        return None
    return next((c for c in sorted(sim.objects.openable & sim.objects.receptacles)
                 if not sim.is_open(c) and sim.on_receptacle(obj, c)), None)


def _search(env: LLfTCEnv, verb: Action, target: int, max_nodes: int, done=None) -> Plan | None:
    """Shortest navigation prefix after which ``verb`` on ``target`` succeeds and completes
    the current sub-goal (or makes ``done()`` true)."""
    root = env.snapshot()
    index = env.subgoal_index

    def achieves() -> bool:
        if not env.state["reachable"][target] and verb is not Action.PutObject:
            return False
        snap = env.snapshot()
        result, _ = env.step_action(verb, target)
        ok = result.success and (done() if done is not None else env.subgoal_index > index)
        env.restore(snap)
        return ok

    with env.using(navigation="teleport"):
        try:
            if achieves():
                return [(verb, target)]
            frontier = deque([(root, [])])
            seen = {_key(env)}
            nodes = 0
            while frontier and nodes < max_nodes:
                snap, path = frontier.popleft()
                nodes += 1
                for a in SEARCH_ACTIONS:
                    env.restore(snap)
                    result, _ = env.step_action(a)
                    if not result.success:
                        continue
                    k = _key(env)
                    if k in seen:
                        continue
                    seen.add(k)
                    if achieves():
                        return path + [(a, -1), (verb, target)]
                    frontier.append((env.snapshot(), path + [(a, -1)]))
            return None
        finally:
            env.restore(root)
