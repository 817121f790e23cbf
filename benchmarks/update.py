"""Time of one ``Method.update`` of every learning method on the same realistic buffer.

    python benchmarks/update.py [--repeats 15] [--steps 20] [--optimizer adam|sgd] [--batch 32]

The buffer is what the default preset's pi_theta trains from late in a run: 300 entries,
60 of each of 5 tasks (tasks 0-3 are the past tasks, 4 the current one), the ``default``
features (x, y, z, cos heading, sin heading; headings on the four compass points), random
verbs; pi_theta is the preset's 100-100 MLP, trained with Adam (the default preset's; the
paper preset's plain SGD with ``--optimizer sgd``), lr 0.001, 20 steps per update, all train
entries per step, torch on 1 thread (as runs are). EWC and online EWC first close the visits
of tasks 0-3 (their Fishers), so the penalty has 4 past tasks.

Every repeat restores each method's starting state (net, optimizer, counters) and times
one update; the methods take turns within a repeat, so a load spike on the machine hits
them alike. Prints the median ms, wall and this thread's CPU time (the steadier one when
other jobs share the cores; numpy's BLAS threads, which GEM's QP may wake, are not in it),
each with its ratio to finetune's median from the same run, beside three references kept here
only for that: GEM and A-GEM unfused (the loss's backward, then the memories' batched
backward, ``fuse = False``) and GEM with one buffer read and one backward per past task at
every step. DER++ reads the buffer with its stored logits (a buffer made with
``logits_dim``, the same entries plus pi_theta's logits of each), and LwF distils to a
frozen copy taken at the task switch. Then one update of the library's GEM against the
per-task and the unfused GEM, and of A-GEM against the unfused A-GEM, from the same
parameters: whether they end at bit-identical parameters; DER++ against ER at the same batch
sizes (``--batch`` current entries per step, ``er.replay_batch`` = ``derpp.memory_batch`` =
``--batch``): the ratio of their medians; last, the cost of EWC's Fisher (once per task visit).
"""
from __future__ import annotations

import llftc_bench  # noqa: F401  (first: its import pins the CPU before torch and numpy load)

# isort: split
import argparse
import copy
import math
import os
import statistics
import time

import torch
from tensordict import TensorDict

from llftc_bench.llftc.buffer import SharedBuffer
from llftc_bench.llftc.features import feature_dim
from llftc_bench.llftc.policy_net import PolicyNet
from llftc_bench.methods import make_method
from llftc_bench.methods.agem import AGEM
from llftc_bench.methods.base import Method
from llftc_bench.methods.gem import GEM
from llftc_bench.methods.memories import PastMemories
from llftc_bench.sim.actions.vocabulary import NUM_ACTIONS

METHODS = ("finetune", "gem", "agem", "er", "ewc", "ewc_online", "joint", "single", "derpp", "lwf")
TASKS, PER_TASK, CURRENT = 5, 60, 4


def realistic_buffer(seed: int = 0, logits: bool = False, bounded: bool = True) -> SharedBuffer:
    """300 entries, 60 per task, ``default`` features, as the trainer's buffer holds them; with
    ``logits``, each entry's stored logits too (drawn after the other keys, so they are the same);
    not ``bounded``: the same entries in an unbounded buffer (joint's)."""
    dim = feature_dim("default")
    gen = torch.Generator().manual_seed(seed)
    buf = SharedBuffer(capacity=TASKS * PER_TASK if bounded else None, feature_dim=dim, headroom=200,
                       logits_dim=NUM_ACTIONS if logits else None)
    for task in range(TASKS):
        n = PER_TASK
        heading = torch.randint(4, (n,), generator=gen).float() * (math.pi / 2)
        feats = torch.stack([torch.rand(n, generator=gen) * 8 - 4, torch.rand(n, generator=gen) * 8 - 4,
                             torch.zeros(n), heading.cos(), heading.sin()], dim=1)
        buf.extend(TensorDict({
            "features": feats, "action": torch.randint(NUM_ACTIONS, (n,), generator=gen),
            "object": torch.full((n,), -1), "B": torch.rand(n, generator=gen) * 50,
            "task": torch.full((n,), task), "epoch": torch.zeros(n, dtype=torch.int64),
            "episode": torch.full((n,), task, dtype=torch.int64),
            **({"logits": torch.randn(n, NUM_ACTIONS, generator=gen)} if logits else {})}, batch_size=[n]))
    return buf


class PerTaskGEM(GEM):
    """The reference GEM: one buffer read, one forward and backward of the loss, then one ``torch.autograd.grad``
    per past task, at every step (the projection and the step re-projection are the library's)."""

    def data_loss(self, batch: TensorDict) -> torch.Tensor:
        return Method.data_loss(self, batch)

    def backward(self, loss: torch.Tensor, penalty: torch.Tensor) -> None:
        loss.backward()

    def step_gradients(self, task: int, buffer: SharedBuffer) -> tuple[PastMemories, torch.Tensor]:
        past = PastMemories(buffer, task, self.num_updates)
        if not past.tasks:
            return past, torch.zeros(0, sum(p.numel() for p in self.params))
        return past, torch.stack([self.grad_of(buffer.entries(tasks=[k])) for k in past.tasks])


class UnfusedGEM(GEM):
    """GEM with the loss's backward and its memories' batched backward apart (``fuse = False``)."""

    fuse = False


class UnfusedAGEM(AGEM):
    """A-GEM with the loss's backward and the reference sample's apart (``fuse = False``)."""

    fuse = False


def prepared(method: Method, buf: SharedBuffer) -> Method:
    """EWC's past visits closed (their Fishers taken); every method one warm-up update."""
    for task in range(CURRENT):
        method.after_task(task, buf)
    if method.name == "lwf":  # its copy taken at the switch from the last past task to the current one
        method.before_task(CURRENT - 1, buf)
        method.before_task(CURRENT, buf)
    return method


def time_updates(methods: dict[str, Method], buf: SharedBuffer, repeats: int,
                 buffers: dict[str, SharedBuffer] | None = None) -> dict[str, tuple[list[float], list[float]]]:
    """ms of one update per repeat per method, each from the method's starting state (on
    ``buffers[name]`` where given, else ``buf``): (wall, this thread's CPU)."""
    buffers = buffers or {}
    start = {name: copy.deepcopy(m.state_dict()) for name, m in methods.items()}
    times: dict[str, tuple[list[float], list[float]]] = {name: ([], []) for name in methods}
    for r in range(repeats + 1):              # repeat 0 is the warm-up
        for name, m in methods.items():
            m.load_state_dict(copy.deepcopy(start[name]))
            t, c = time.perf_counter(), time.thread_time()
            m.update(CURRENT, buffers.get(name, buf))
            dt, dc = (time.perf_counter() - t) * 1e3, (time.thread_time() - c) * 1e3
            if r:
                times[name][0].append(dt)
                times[name][1].append(dc)
    return times


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--optimizer", choices=("adam", "sgd"), default="adam")
    ap.add_argument("--batch", type=int, default=32, help="batch sizes of the DER++ vs ER comparison")
    args = ap.parse_args()
    buf = realistic_buffer()
    with_logits = realistic_buffer(logits=True)
    dim = feature_dim("default")
    kw = dict(steps=args.steps, optimizer=args.optimizer, lr=1e-3)

    def net() -> PolicyNet:
        torch.manual_seed(0)
        return PolicyNet(dim)

    methods = {name: prepared(make_method(name, net(), **kw), buf) for name in METHODS}
    methods["gem (unfused: the loss's backward apart)"] = UnfusedGEM(net(), **kw)
    methods["agem (unfused)"] = UnfusedAGEM(net(), **kw)
    methods["gem (per-task backward)"] = PerTaskGEM(net(), **kw)
    times = time_updates(methods, buf, args.repeats, {"derpp": with_logits, "joint": realistic_buffer(bounded=False)})
    wall = {name: statistics.median(ts[0]) for name, ts in times.items()}
    cpu = {name: statistics.median(ts[1]) for name, ts in times.items()}
    print(f"one update: {args.steps} steps, {len(buf)} entries ({TASKS} tasks x {PER_TASK}, current {CURRENT}), "
          f"features 'default' ({dim}), MLP 100-100, {args.optimizer}, torch threads {torch.get_num_threads()}, "
          f"median of {args.repeats}; load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print("(wall ms and this thread's CPU ms: on a loaded machine the CPU time is the steadier figure)")
    print(f"{'method':42s} {'ms':>8s} {'x finetune':>11s} {'cpu ms':>8s} {'x finetune':>11s}")
    for name in times:
        print(f"{name:42s} {wall[name]:8.2f} {wall[name] / wall['finetune']:11.2f} {cpu[name]:8.2f} "
              f"{cpu[name] / cpu['finetune']:11.2f}")

    # the library's GEM and A-GEM take the references' steps
    print()
    for fused, ref in ((make_method("gem", net(), **kw), PerTaskGEM(net(), **kw)),
                       (make_method("gem", net(), **kw), UnfusedGEM(net(), **kw)),
                       (make_method("agem", net(), **kw), UnfusedAGEM(net(), **kw))):
        s_new, s_ref = fused.update(CURRENT, buf), ref.update(CURRENT, buf)
        pairs = [(a.detach(), b.detach()) for a, b in zip(fused.net.parameters(), ref.net.parameters(), strict=True)]
        same = all(torch.equal(a, b) for a, b in pairs)
        diff = max(float((a - b).abs().max()) for a, b in pairs) if pairs else 0.0
        print(f"{fused.name} vs {type(ref).__name__}: parameters after one update bit-identical: {same} (largest "
              f"difference {diff:.3g}); projections {s_new['projections']:.0f} vs {s_ref['projections']:.0f} of "
              f"{args.steps} steps")

    b = args.batch
    pair = {f"er (batch {b}, replay_batch {b})": make_method("er", net(), **kw, batch_size=b, replay_batch=b),
            f"derpp (batch {b}, memory_batch {b})": make_method("derpp", net(), **kw, batch_size=b, memory_batch=b)}
    er_name, derpp_name = pair
    pair_times = time_updates(pair, buf, args.repeats, {derpp_name: with_logits})
    pm = {name: statistics.median(ts[0]) for name, ts in pair_times.items()}
    print(f"\n{er_name}: {pm[er_name]:.2f} ms; {derpp_name}: {pm[derpp_name]:.2f} ms; derpp / er = "
          f"{pm[derpp_name] / pm[er_name]:.2f}x (full batches, above: {wall['derpp'] / wall['er']:.2f}x)")

    ewc = make_method("ewc", net(), **kw)
    fisher = []
    for _ in range(args.repeats):
        t = time.perf_counter()
        ewc.after_task(CURRENT, buf)
        fisher.append((time.perf_counter() - t) * 1e3)
    print(f"ewc Fisher of one task ({PER_TASK} entries, once per task visit): {statistics.median(fisher):.2f} ms")


if __name__ == "__main__":
    main()
