"""Cost of the TorchRL path against the fast path, in ms per action, for pi, pi_theta and random.

The TorchRL path executes every action with ``env.step`` (a TensorDict action, the step's
TensorDicts, the action masks of the observation); the fast path calls
``LLfTCEnv.step_action`` (:func:`llftc_bench.agents.rollout.run_episode` with ``fast=True``).
Both run the same episodes (same seeds, same actors) in one process, alternating, and must
give the same episodes (checked: success, actions, failed actions)::

    PYTHONPATH=$PWD python benchmarks/torchrl_path.py [--scene kitchen] [--episodes 3] [--max-actions 200]
"""
from __future__ import annotations

import llftc_bench  # noqa: F401  (first: its import pins the CPU before torch and numpy load)

# isort: split
import argparse
import time

import numpy as np
import torch

from llftc_bench.agents.actors import GreedyActor, PiActor, RandomActor
from llftc_bench.agents.rollout import _torchrl_step, run_episode
from llftc_bench.env.llftc_env import LLfTCEnv
from llftc_bench.llftc.features import feature_dim
from llftc_bench.llftc.policy_net import PolicyNet
from llftc_bench.llftc.registry import INITIAL_POLICIES
from llftc_bench.sim.actions.vocabulary import Action

FEATURES = "default"


def actor(policy: str, seed: int, net: PolicyNet):
    if policy == "pi":
        return PiActor(INITIAL_POLICIES["rrt"](), np.random.default_rng(seed))
    if policy == "pi_theta":
        return GreedyActor(net, FEATURES)
    return RandomActor(seed)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default="kitchen")
    ap.add_argument("--episodes", type=int, default=3)
    ap.add_argument("--max-actions", type=int, default=200)
    args = ap.parse_args()
    torch.manual_seed(0)
    net = PolicyNet(feature_dim(FEATURES))
    env = LLfTCEnv(args.scene, max_actions=args.max_actions)
    print(f"scene {args.scene}, {args.episodes} episodes per policy and path, max {args.max_actions} actions")
    print(f"{'policy':<10}{'torchrl ms/action':>19}{'fast ms/action':>16}{'ratio':>8}")
    for policy in ("pi", "pi_theta", "random"):
        spent = {True: 0.0, False: 0.0}
        actions = {True: 0, False: 0}
        for ep in range(args.episodes):
            outcome = {}
            for fast in ((False, True) if ep % 2 == 0 else (True, False)):  # alternate which path goes first
                t0 = time.perf_counter()
                res = run_episode(env, actor(policy, ep, net), 100 + ep, args.max_actions, FEATURES, fast=fast)
                spent[fast] += time.perf_counter() - t0
                actions[fast] += res.actions
                outcome[fast] = (res.success, res.actions, res.failed_actions)
            if outcome[True] != outcome[False]:
                raise SystemExit(f"{policy} episode {ep}: the paths differ: torchrl {outcome[False]}, fast {outcome[True]}")
        slow, quick = (1000 * spent[f] / max(actions[f], 1) for f in (False, True))
        print(f"{policy:<10}{slow:>19.2f}{quick:>16.2f}{slow / quick:>8.3f}")
    # the bookkeeping alone: a verb the executor refuses at once (Pickup of the fridge, never
    # pickable), so nearly all of the time is the path's own
    td = env.reset(seed=0)
    n = 500
    t0 = time.perf_counter()
    for _ in range(n):
        env.step_action(Action.PickupObject, env.object_names.index("fridge"))
    fast = (time.perf_counter() - t0) / n
    t0 = time.perf_counter()
    for _ in range(n):
        td = _torchrl_step(env, td, Action.PickupObject, env.object_names.index("fridge"))
    slow = (time.perf_counter() - t0) / n
    print(f"a refused verb: torchrl {1000 * slow:.3f} ms, fast {1000 * fast:.3f} ms: the TorchRL path adds "
          f"{1000 * (slow - fast):.3f} ms per action")
    env.close()


if __name__ == "__main__":
    main()
