"""Goal tasks (paper section 3.2): what must become true in a scene, and how far an episode got.

The one place of the benchmark's goal logic: parsing and validating goal-task files, the
predicate of each sub-goal (:func:`holds`, read off a scene) and the progress through the
ordered sub-goals (:func:`advance`), and whether the task can no longer succeed
(:func:`dropped`). The ManiSkill scene's ``evaluate`` and every verb step
(:func:`llftc_bench.sim.actions.episode.take_step`) come from these functions.

A goal task is a JSON file under ``configs/tasks/``::

    {"object": "apple", "status": "PickUp"}
    {"object": "fridge", "status": "Open"}
    {"object": "light_switch", "status": "ToggleOn"}
    {"object": "apple", "status": "Put", "receptacle": "table"}
    {"subgoals": [{"object": "fridge", "status": "Open"},
                  {"object": "apple", "status": "PickUp"},
                  {"object": "apple", "status": "Put", "receptacle": "table"}]}

The last form is the paper's future work ("take the egg from the fridge"): an ordered
list of sub-goals, each completed in turn. Departures from the paper: the paper names
the object by an AI2-THOR object id with its position baked in ("Apple - x - y - z"),
so a goal task could silently never finish in a scene that lacks that id; here objects are
named by their scene name and a goal task is validated against the scene before anything
runs (:func:`validate_goal`). Completion is a predicate on simulator state
(:func:`holds`), never a flag a policy sets.

Names: a *goal task* (:class:`GoalTask`, ``goal``) is what must become true; a *task*
is a scene with a goal task (the unit of continual learning); ``goal_file`` is a goal
task's JSON file. Which object can reach which status comes from the object catalog
(:mod:`llftc_bench.sim.scene.catalog`).
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path
from typing import Protocol

from llftc_bench.resources import CONFIG_DIR
from llftc_bench.sim.actions.vocabulary import Action
from llftc_bench.sim.scene.catalog import Capability, SceneObjects


class Status(StrEnum):
    """The end status a sub-goal asks for, and the object capability it needs."""

    PickUp = "PickUp"
    Put = "Put"
    Open = "Open"
    Close = "Close"
    ToggleOn = "ToggleOn"
    ToggleOff = "ToggleOff"


#: the verb that achieves each status (the paper's heuristic "do the goal action")
STATUS_VERB: dict[Status, Action] = {
    Status.PickUp: Action.PickupObject,
    Status.Put: Action.PutObject,
    Status.Open: Action.OpenObject,
    Status.Close: Action.CloseObject,
    Status.ToggleOn: Action.ToggleObjectOn,
    Status.ToggleOff: Action.ToggleObjectOff,
}
#: the catalog capability the sub-goal's object needs for each status (Put: the object is
#: pickable; its receptacle must be a receptacle)
STATUS_CAPABILITY: dict[Status, Capability] = {
    Status.PickUp: Capability.PICKABLE, Status.Put: Capability.PICKABLE, Status.Open: Capability.OPENABLE,
    Status.Close: Capability.OPENABLE, Status.ToggleOn: Capability.TOGGLEABLE, Status.ToggleOff: Capability.TOGGLEABLE,
}


class GoalError(ValueError):
    """A goal task that cannot run in its scene; the message names the field and the fix."""


@dataclass(frozen=True)
class SubGoal:
    """One predicate: ``object`` reaches ``status`` (onto/into ``receptacle`` for Put)."""

    object: str
    status: Status
    receptacle: str | None = None

    @property
    def verb(self) -> Action:
        """The action whose success completes this sub-goal."""
        return STATUS_VERB[self.status]

    @property
    def target(self) -> str:
        """The object the completing action is applied to (the receptacle for Put)."""
        return self.receptacle if self.status is Status.Put else self.object

    def describe(self) -> str:
        into = f" -> {self.receptacle}" if self.receptacle else ""
        return f"{self.status.value}({self.object}{into})"


@dataclass(frozen=True)
class GoalTask:
    """An ordered, non-empty tuple of sub-goals; a single-goal task has one."""

    name: str
    subgoals: tuple[SubGoal, ...]

    def describe(self) -> str:
        return " then ".join(g.describe() for g in self.subgoals)


def _parse_subgoal(raw: object, where: str) -> SubGoal:
    if not isinstance(raw, dict):
        raise GoalError(f"{where}: expected an object like {{\"object\": \"apple\", \"status\": \"PickUp\"}}, got {raw!r}")
    unknown = set(raw) - {"object", "status", "receptacle"}
    if unknown:
        raise GoalError(f"{where}: unknown field(s) {sorted(unknown)}; allowed: object, status, receptacle")
    if "object" not in raw or not isinstance(raw["object"], str):
        raise GoalError(f"{where}.object: missing or not a string (got {raw.get('object')!r}); name a scene object, e.g. \"apple\"")
    statuses = [s.value for s in Status]
    if raw.get("status") not in statuses:
        raise GoalError(f"{where}.status: {raw.get('status')!r} is not a status; expected one of {statuses}")
    status = Status(raw["status"])
    rec = raw.get("receptacle")
    if status is Status.Put and not isinstance(rec, str):
        raise GoalError(f"{where}.receptacle: status Put needs a receptacle name (got {rec!r}), e.g. \"table\"")
    if status is not Status.Put and rec is not None:
        raise GoalError(f"{where}.receptacle: only status Put takes a receptacle (status is {status.value}); remove the field")
    return SubGoal(raw["object"], status, rec)


def parse_goal(raw: object, name: str = "task") -> GoalTask:
    """A :class:`GoalTask` from decoded JSON; :class:`GoalError` names the bad field."""
    if isinstance(raw, dict) and "subgoals" in raw:
        if set(raw) - {"subgoals", "name"}:
            raise GoalError(f"{name}: with 'subgoals' only 'name' may stand beside it; got fields {sorted(raw)}")
        subs = raw["subgoals"]
        if not isinstance(subs, list) or not subs:
            raise GoalError(f"{name}.subgoals: expected a non-empty list of sub-goals, got {subs!r}")
        goals = tuple(_parse_subgoal(g, f"{name}.subgoals[{i}]") for i, g in enumerate(subs))
        return GoalTask(str(raw.get("name", name)), goals)
    return GoalTask(name, (_parse_subgoal(raw, name),))


GOAL_DIR = CONFIG_DIR / "tasks"


def goal_file(name_or_path: str) -> Path:
    """``pickup_apple`` -> ``configs/tasks/pickup_apple.json``; a ``.json`` path is kept."""
    return Path(name_or_path) if str(name_or_path).endswith(".json") else GOAL_DIR / f"{name_or_path}.json"


def load_goal(path: str | Path) -> GoalTask:
    """Read and parse a goal-task JSON file; errors name the file."""
    path = Path(path)
    try:
        raw = json.loads(path.read_text())
    except FileNotFoundError:
        shipped = sorted(p.stem for p in GOAL_DIR.glob("*.json"))
        raise GoalError(f"goal-task file {path} does not exist; shipped tasks: {shipped}") from None
    except json.JSONDecodeError as e:
        raise GoalError(f"{path}: not valid JSON ({e.msg} at line {e.lineno}, column {e.colno})") from None
    except (OSError, UnicodeDecodeError, RecursionError) as e:  # a folder, unreadable, binary, too deep
        raise GoalError(f"{path}: cannot be read as a goal-task file ({type(e).__name__}: {e}); expected a "
                        "JSON goal task, e.g. configs/tasks/pickup_apple.json") from None
    try:
        return parse_goal(raw, path.stem)
    except GoalError as e:
        raise GoalError(f"{path}: {e}") from None


def validate_goal(goal: GoalTask, scene: str, objects: SceneObjects) -> None:
    """Raise :class:`GoalError` listing every problem of ``goal`` in scene ``scene`` (its name) at once."""
    problems = []
    for i, g in enumerate(goal.subgoals):
        where = f"{goal.name}.subgoals[{i}]" if len(goal.subgoals) > 1 else goal.name
        cap = STATUS_CAPABILITY[g.status]
        have = sorted(objects.with_capability(cap))
        if g.object not in objects.names:
            problems.append(f"{where}.object: scene {scene!r} has no object {g.object!r}; it has {list(objects.names)}")
        elif g.object not in have:
            problems.append(f"{where}.object: {g.object!r} is not {cap} in scene {scene!r}, so status "
                            f"{g.status.value} cannot happen; {cap} objects there: {have}")
        if g.status is Status.Put and g.receptacle not in objects.receptacles:
            problems.append(f"{where}.receptacle: scene {scene!r} has no receptacle {g.receptacle!r}; "
                            f"its receptacles: {sorted(objects.receptacles)}")
    if problems:
        raise GoalError("goal task does not fit its scene:\n  " + "\n  ".join(problems))


def goal_task(goal: GoalTask | str | Path | list | dict) -> GoalTask:
    """A :class:`GoalTask` from any of the forms a scene accepts: the task itself, a goal-task
    name (``configs/tasks/<name>.json``), a ``.json`` path, or the file's decoded content (one
    sub-goal, a list of them, or ``{"subgoals": [...]}``)."""
    if isinstance(goal, GoalTask):
        return goal
    if isinstance(goal, str | Path):
        return load_goal(goal_file(str(goal)))
    if isinstance(goal, list):
        return parse_goal({"subgoals": goal})
    return parse_goal(goal)


class SceneFacts(Protocol):
    """What the sub-goal predicates read off a scene (:class:`~llftc_bench.sim.scene.household.HouseholdScene`)."""

    held: str | None

    def on_receptacle(self, obj: str, receptacle: str) -> bool: ...

    def on_floor(self, obj: str) -> bool: ...

    def is_open(self, name: str) -> bool: ...

    def is_on(self, name: str) -> bool: ...


def holds(goal: SubGoal, scene: SceneFacts) -> bool:
    """Whether ``goal`` holds in ``scene`` now: PickUp, the object is held; Put, it rests on
    the receptacle and is not held; Open/Close and ToggleOn/ToggleOff, the object's flag."""
    if goal.status is Status.PickUp:
        return scene.held == goal.object
    if goal.status is Status.Put:
        return scene.held != goal.object and scene.on_receptacle(goal.object, goal.receptacle)
    if goal.status in (Status.Open, Status.Close):
        return scene.is_open(goal.object) == (goal.status is Status.Open)
    return scene.is_on(goal.object) == (goal.status is Status.ToggleOn)


def advance(goal: GoalTask, index: int, scene: SceneFacts) -> int:
    """The sub-goal index after ``index`` sub-goals were reached and ``scene`` is as it is now:
    past every following sub-goal that holds, in order (sub-goals are completed in turn, so a
    later one that holds before its predecessors does not count). ``len(goal.subgoals)``: the
    task is complete."""
    subs = goal.subgoals
    while index < len(subs) and holds(subs[index], scene):
        index += 1
    return index


def dropped(goal: GoalTask, scene: SceneFacts) -> bool:
    """Whether an object the goal task must hold or place (of a PickUp or Put sub-goal, reached
    or not) lies on the floor, not held: nothing can reach it there, so the task cannot
    succeed any more (ManiSkill's ``fail``; what ends an episode is
    :mod:`llftc_bench.sim.actions.episode`'s contract)."""
    return any(g.status in (Status.PickUp, Status.Put) and scene.held != g.object and scene.on_floor(g.object)
               for g in goal.subgoals)


__all__ = ["GOAL_DIR", "STATUS_CAPABILITY", "STATUS_VERB", "GoalError", "GoalTask", "SceneFacts", "Status",
           "SubGoal", "advance", "dropped", "goal_file", "goal_task", "holds", "load_goal", "parse_goal", "validate_goal"]
