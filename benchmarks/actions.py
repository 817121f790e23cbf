"""Wall time per discrete action and backend, and MoveAhead against raw PhysX.

    python benchmarks/actions.py [--repeats 30]

Prints, for each action type, the median wall time with the ``physical`` and the
``teleport`` navigation backend (interactions also with the ``physical`` grasp), then
the ratio of physical MoveAhead's wall time to the wall time of the raw PhysX substeps
it takes (the same number of ``px.step()`` calls with the robot driving, timed in the
same run), and the process's peak resident memory.

Interactions are timed from states the oracle planner reaches (the apple in reach, the
fridge handle in reach, ...), restoring the snapshot before every repetition.
"""
from __future__ import annotations

import argparse
import resource
import statistics
import time

from llftc_bench.env.llftc_env import LLfTCEnv
from llftc_bench.env.planner import plan_task
from llftc_bench.sim.actions.vocabulary import Action


def timed(env: LLfTCEnv, snap, verb: Action, obj: int, repeats: int) -> tuple[float, str, int]:
    """Median wall time (ms) of ``verb`` from ``snap``; '' or 'k/n ok' if some failed; PhysX substeps."""
    times, ok, px = [], 0, 0
    for _ in range(repeats):
        env.restore(snap)
        t = time.perf_counter()
        r = env.executor.execute(verb, obj)
        times.append((time.perf_counter() - t) * 1e3)
        ok += r.success
        px = r.physx_steps
    return statistics.median(times), ("" if ok == repeats else f" ({ok}/{repeats} ok)"), px


def state_before(scene: str, task: str, grasp: str = "magic") -> tuple[LLfTCEnv, object, int]:
    """An env in the state just before the plan's last action, its snapshot and that action's object."""
    env = LLfTCEnv(scene, task, navigation="teleport", grasp=grasp, seed=0)
    env.reset(seed=0)
    plan = plan_task(env)
    env.reset(seed=0)
    for verb, obj in plan[:-1]:
        env.step_action(verb, obj)
    return env, env.snapshot(), plan[-1][1]


def raw_physx_ms(env: LLfTCEnv, n_substeps: int, repeats: int) -> float:
    """Median wall time (ms) of ``n_substeps`` bare ``px.step()`` calls with the base driving."""
    ex = env.executor.drive
    snap = env.snapshot()
    times = []
    for _ in range(repeats):
        env.restore(snap)
        ex.set_base_velocity(0.3, 0.0, 0.0)  # moving, as during a MoveAhead
        t = time.perf_counter()
        for _ in range(n_substeps):
            ex.px.step()
        times.append((time.perf_counter() - t) * 1e3)
    env.restore(snap)
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=30)
    args = ap.parse_args()
    n = args.repeats
    rows = []

    # navigation: from the kitchen's start (free space ahead, behind and to the sides)
    env = LLfTCEnv("kitchen", navigation="teleport", seed=0)
    env.reset(seed=0)
    env.step_action(Action.MoveAhead)
    env.step_action(Action.MoveAhead)
    snap = env.snapshot()
    nav = [Action.MoveAhead, Action.MoveBack, Action.MoveLeft, Action.MoveRight, Action.RotateLeft,
           Action.RotateRight, Action.LookUp, Action.LookDown, Action.Done]
    move_physx = 0
    for verb in nav:
        cells = []
        for backend in ("physical", "teleport"):
            with env.using(navigation=backend):
                ms, ok, px = timed(env, snap, verb, -1, n)
            if verb is Action.MoveAhead and backend == "physical":
                move_ms, move_physx = ms, px
            cells.append(f"{ms:7.2f} ms{ok}")
        rows.append((verb.name, *cells, "-"))
    with env.using(navigation="physical"):
        raw_ms = raw_physx_ms(env, move_physx, n)
    env.close()

    # interactions, each from a state where it succeeds
    setups = [("kitchen", "pickup_apple", Action.PickupObject), ("dining", "open_fridge", Action.OpenObject),
              ("living", "light_on", Action.ToggleObjectOn), ("kitchen", "pickup_mug", Action.PickupObject)]
    for scene, task, verb in setups:
        env, snap, obj = state_before(scene, task)
        cells = []
        for backend in ("physical", "teleport"):
            with env.using(navigation=backend):
                ms, ok, _ = timed(env, snap, verb, obj, n)
            cells.append(f"{ms:7.2f} ms{ok}")
        name = f"{verb.name}({env.object_names[obj]}) [{scene}]"
        env.close()
        if verb is Action.PickupObject:  # the IK + friction grasp, from a pose its own planner found
            env, snap, obj = state_before(scene, task, grasp="physical")
            ms, ok, _ = timed(env, snap, verb, obj, max(3, n // 5))
            cells.append(f"{ms:7.2f} ms{ok}")
            env.close()
        else:
            cells.append("-")
        rows.append((name, *cells))

    print(f"{'action':34s} {'physical':>14s} {'teleport':>14s} {'physical grasp':>16s}")
    for r in rows:
        print(f"{r[0]:34s} {r[1]:>14s} {r[2]:>14s} {r[3]:>16s}")
    print()
    print(f"physical MoveAhead: {move_ms:.2f} ms for {move_physx} PhysX substeps; "
          f"the same substeps alone: {raw_ms:.2f} ms; ratio {move_ms / raw_ms:.2f}")
    print(f"peak resident memory: {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MB")


if __name__ == "__main__":
    main()
