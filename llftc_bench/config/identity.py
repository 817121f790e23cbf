"""A run's identity: the config hash (what can change its numbers) and the task-order id."""
from __future__ import annotations

import hashlib
import json

from llftc_bench.config.schema import Config, all_leaves


def config_hash(config: Config) -> str:
    """12 hex characters identifying everything that can change a run's numbers.

    Left out (``results=False`` fields): seed, output, run_name, wandb, wandb_project,
    wandb_entity, checkpoint_every,
    video, resume, overwrite; fields declared with ``hash_default=False`` while they hold
    their default (they were added later, and their default is what runs did before); and the ORDER of the (scene, task) sequence: the same tasks
    in another order hash alike, so the leaderboard averages a method over seeds and task
    orders and counts both (:func:`order_id` tells the orders apart). Runs with one hash are
    replicates. Scenes and tasks enter by name or path, not by file content.
    """
    d = config.to_dict()
    for leaf in all_leaves(config.method):
        if not leaf.results or (not leaf.hash_default and leaf.get(config) == leaf.default):
            (d[leaf.section] if leaf.section else d).pop(leaf.key)
    for section in [k for k, v in d.items() if v == {}]:   # a section whose every field was left out
        d.pop(section)
    d["scenes"], d["tasks"] = "unordered", sorted(zip(config.scenes, config.tasks, strict=False))
    blob = json.dumps(d, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(blob.encode()).hexdigest()[:12]


def order_id(config: Config) -> str:
    """4 hex characters of the (scene, task) order, which :func:`config_hash` leaves out."""
    blob = json.dumps([list(config.scenes), list(config.tasks)])
    return hashlib.sha256(blob.encode()).hexdigest()[:4]
