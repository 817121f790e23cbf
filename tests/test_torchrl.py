"""TorchRL-native use on the real scenes: specs and masks on every scene, masked random
rollouts, pi_theta as a TensorDictModule, the README example, a run on TransformedEnvs."""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
import torch
from conftest import stable
from torchrl.envs import StepCounter, Transform, TransformedEnv
from torchrl.envs.utils import check_env_specs

from llftc_bench.agents.actors import VALID, GreedyActor
from llftc_bench.cli import run
from llftc_bench.config import parse_cli
from llftc_bench.env.llftc_env import LLfTCEnv, base_of
from llftc_bench.llftc.features import feature_dim, features
from llftc_bench.llftc.initial_policy import applicable_verbs
from llftc_bench.llftc.policy_module import pi_theta_policy
from llftc_bench.llftc.policy_net import PolicyNet
from llftc_bench.sim.actions.vocabulary import MOVEMENT, TAKES_OBJECT, Action
from llftc_bench.sim.scene.ids import SCENE_IDS

README = Path(__file__).resolve().parents[1] / "README.md"


def valid_pairs(env: LLfTCEnv) -> set[tuple[int, int]]:
    """The valid (verb, object) pairs by the definition, written out independently of the
    env's vectorised masks: movement with any object; Drop while holding; an interaction on
    a reachable object that has the verb in the catalog and that applicable_verbs offers."""
    n = len(env.object_names)
    st = env.state
    pairs = {(int(v), o) for v in MOVEMENT for o in range(n)}
    if bool(st["held"].any()):
        pairs |= {(int(Action.DropHandObject), o) for o in range(n)}
    for i in np.flatnonzero(st["reachable"].numpy()):
        for v in applicable_verbs(st, int(i)):
            if v in env.object_verbs[env.object_names[i]]:
                pairs.add((int(v), int(i)))
    return pairs


@pytest.mark.parametrize("scene", tuple(SCENE_IDS))
def test_specs_and_masked_random_rollout_on_every_scene(env_cache, scene):
    env = env_cache(scene)
    check_env_specs(env)
    torch.manual_seed(0)
    td = env.reset(seed=0)
    n = len(env.object_names)
    kinds = set()
    for _ in range(40):  # random valid actions, stepped one by one to check each against the state
        assert {(v, o) for v in range(16) for o in range(n) if td["object_mask"][v, o]} == valid_pairs(env)
        assert torch.equal(td["action_mask"], td["object_mask"].any(-1))
        assert not td["action_mask"][Action.Done]
        td = env.rand_action(td)
        verb, obj = int(td["action"]), int(td["object"])
        assert (verb, obj) in valid_pairs(env)
        kinds.add("interaction" if Action(verb) in TAKES_OBJECT else "movement")
        td = env.step(td)["next"]
    assert "movement" in kinds
    # TorchRL's own rollout without a policy goes through the same rand_action
    roll = TransformedEnv(env, StepCounter(30)).rollout(30)
    assert roll["object_mask"][torch.arange(len(roll)), roll["action"], roll["object"]].all()


def test_random_rollout_picks_up_when_it_can(env_cache):
    """In living the apple is reachable after 7 MoveAhead (the oracle plan): the mask then
    offers PickupObject on the apple and a masked random step can take it."""
    env = env_cache("living")
    td = env.reset(seed=0)
    for _ in range(7):
        td = env.step(td.update({"action": torch.tensor(int(Action.MoveAhead)), "object": torch.tensor(0)}))["next"]
    apple = env.object_names.index("apple")
    assert bool(td["object_mask"][Action.PickupObject, apple])
    assert not bool(td["object_mask"][Action.PickupObject, env.object_names.index("fridge")])  # not pickable
    assert not bool(td["object_mask"][Action.PutObject].any())  # nothing held


def test_pi_theta_policy_is_the_masked_argmax(env_cache):
    env = env_cache("kitchen")
    torch.manual_seed(3)
    net = PolicyNet(feature_dim("default"))
    policy = pi_theta_policy(net, "default")
    roll = env.rollout(12, policy=policy, auto_reset=True, tensordict=None)
    for i in range(len(roll)):
        step = roll[i]
        with torch.no_grad():
            logits = net(features(step, "default"))
        best = max((float(logits[v]), v) for v in range(16) if step["action_mask"][v])[1]
        assert int(step["action"]) == best
        assert bool(step["object_mask"][best, int(step["object"])])


def test_greedy_actor_equals_the_net_greedy_choice(env_cache):
    env = env_cache("kitchen")
    env.reset(seed=0)
    torch.manual_seed(1)
    net = PolicyNet(feature_dim("default"))
    actor = GreedyActor(net, "default")
    actor.reset(env)
    for failed in (set(), {1, 5}, set(range(1, 16)) - {9}):
        actor.failed = set(failed)
        valid = torch.ones(16, dtype=torch.bool)
        valid[list(failed)] = False
        valid[Action.Done] = False
        expect = net.greedy(features(env.state, "default"), valid)
        td = env.state.copy()
        td.set(VALID, valid)
        assert int(actor.policy(td)["action"]) == expect  # the TorchRL policy of the same choice
        assert int(actor.propose(env, last_success=False).verb) == expect


def test_readme_example_runs():
    text = README.read_text()
    code = re.search(r"<!-- example: torchrl -->\n```python\n(.*?)```", text, re.S).group(1)
    assert "TransformedEnv(LLfTCEnv(\"kitchen\", \"pickup_apple\"), StepCounter(200))" in code
    exec(compile(code, str(README), "exec"), {})


def test_base_of_reaches_the_llftc_env_through_transforms(env_cache):
    env = env_cache("kitchen")
    assert base_of(env) is env
    assert base_of(TransformedEnv(TransformedEnv(env, StepCounter()), StepCounter())) is env
    with pytest.raises(TypeError, match="not an LLfTCEnv"):
        base_of(object())


class CountSteps(Transform):
    """Counts the TorchRL steps that pass through it."""

    def __init__(self):
        super().__init__()
        self.steps = 0

    def _step(self, tensordict, next_tensordict):
        self.steps += 1
        return next_tensordict


def test_a_run_on_transformed_envs_equals_the_plain_run(tmp_path):
    """A bare LLfTCEnv acts through step_action, a wrapped one through env.step (every
    executed action of pi, pi_theta and random passes its transforms): the same episodes."""
    flags = ["--config", "configs/smoke.yaml", "--epochs", "1", "--env.max-actions", "60", "--wandb", "disabled"]
    results, counters = [], []

    def wrap(e):
        counters.append(CountSteps())
        return TransformedEnv(e, counters[-1])

    for name, wrapper in (("plain", None), ("wrapped", wrap)):
        parts = run.build(parse_cli(flags), tmp_path / name, wrap_env=wrapper)
        if wrapper is not None:
            assert all(isinstance(e, TransformedEnv) for e in parts.envs)
        parts.trainer.run()
        res = parts.checkpoints.results(parts.trainer).to_json()
        for env in parts.envs:
            env.close()
        results.append(stable({k: v for k, v in res.items() if k not in ("meta", "run")})["episodes"])
    assert results[0] == results[1] and len(results[0]) > 10
    executed = sum(sum(e["chosen_by"].values()) for e in results[1] if e["policy"] != "llftc")
    assert sum(c.steps for c in counters) == executed > 0
