"""Old names of :mod:`llftc_bench.env.goals` (goal tasks), kept while other packages import them.

``TaskError`` is :class:`~llftc_bench.env.goals.GoalError`, ``load_task`` is ``load_goal``,
``parse_task`` is ``parse_goal``, ``task_path`` is ``goal_file``, ``validate_task`` is
``validate_goal``, ``TASK_DIR`` is ``GOAL_DIR``; ``SceneObjects`` lives in
:mod:`llftc_bench.sim.catalog`. New code imports from :mod:`llftc_bench.env.goals`.
"""
from __future__ import annotations

from llftc_bench.env.goals import GOAL_DIR as TASK_DIR
from llftc_bench.env.goals import STATUS_CAPABILITY, STATUS_VERB, GoalTask, Status, SubGoal, subgoal_done
from llftc_bench.env.goals import GoalError as TaskError
from llftc_bench.env.goals import goal_file as task_path
from llftc_bench.env.goals import load_goal as load_task
from llftc_bench.env.goals import parse_goal as parse_task
from llftc_bench.env.goals import validate_goal as validate_task
from llftc_bench.sim.catalog import SceneObjects

__all__ = ["STATUS_CAPABILITY", "STATUS_VERB", "TASK_DIR", "GoalTask", "SceneObjects", "Status", "SubGoal",
           "TaskError", "load_task", "parse_task", "subgoal_done", "task_path", "validate_task"]
