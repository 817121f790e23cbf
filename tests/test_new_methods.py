"""DER++, GDumb and LwF on a tiny net and hand-made batches: each loss against the number worked out
by hand (with ``math``, not the method's code), what each trains on, and the buffer's stored logits
(the right rows after a shrink, a checkpoint round trip, refusals)."""
from __future__ import annotations

import copy
import io
import math

import pytest
import torch
import torch.nn.functional as F
from tensordict import TensorDict

from llftc_bench.llftc.buffer import LOGITS, SharedBuffer
from llftc_bench.methods import make_method
from llftc_bench.methods.single import init_seed


def rows(features, actions, task, B=None, logits=None) -> TensorDict:
    n = len(features)
    src = {"features": torch.tensor(features, dtype=torch.float32), "action": torch.tensor(actions),
           "object": torch.full((n,), -1), "B": torch.tensor(B if B is not None else [0.0] * n),
           "task": torch.full((n,), task), "epoch": torch.zeros(n, dtype=torch.int64),
           "episode": torch.full((n,), task)}
    if logits is not None:
        src[LOGITS] = torch.tensor(logits, dtype=torch.float32)
    return TensorDict(src, batch_size=[n])


def identity_net() -> torch.nn.Linear:
    """logits = features (2 -> 2, W = I, b = 0)."""
    net = torch.nn.Linear(2, 2)
    with torch.no_grad():
        net.weight.copy_(torch.eye(2))
        net.bias.zero_()
    return net


def softplus(x: float) -> float:
    return math.log(1 + math.exp(x))


# ---------------------------------------------------------------- DER++
def derpp_buffer() -> SharedBuffer:
    buf = SharedBuffer(10, 2, headroom=10, num_tasks=2, logits_dim=2)
    buf.extend(rows([[0.0, 2.0]], [0], task=0, logits=[[0.0, 0.0]]))  # the past task's entry
    buf.extend(rows([[1.0, 0.0]], [0], task=1, logits=[[5.0, 5.0]]))  # the current task's
    return buf


def test_derpp_loss_is_ce_plus_alpha_mse_plus_beta_ce_by_hand():
    """Current (1, 0) -> logits (1, 0), action 0: CE = log(1 + e^-1). Memory (0, 2), stored logits
    (0, 0), action 0: MSE = (0 + 4) / 2 = 2, CE = log(1 + e^2). Loss = CE + 0.3 * 2 + 0.5 * log(1 + e^2)."""
    m = make_method("derpp", identity_net(), steps=1, alpha=0.3, beta=0.5)
    stats = m.update(1, derpp_buffer())
    ce, penalty = softplus(-1), 0.3 * 2 + 0.5 * softplus(2)
    assert stats["ce"] == pytest.approx(ce, abs=1e-6)
    assert stats["penalty"] == pytest.approx(penalty, abs=1e-6)
    assert stats["loss"] == pytest.approx(ce + penalty, abs=1e-6)  # 1.9767...


def test_derpp_step_is_the_gradient_of_the_hand_loss():
    """One SGD step of lr 0.1 moves W by -0.1 times the gradient of the loss written out here."""
    m = make_method("derpp", identity_net(), steps=1, alpha=0.3, beta=0.5, lr=0.1)
    m.update(1, derpp_buffer())
    ref = identity_net()
    x, xm, z = torch.tensor([[1.0, 0.0]]), torch.tensor([[0.0, 2.0]]), torch.zeros(1, 2)
    y = torch.tensor([0])
    loss = F.cross_entropy(ref(x), y) + 0.3 * ((ref(xm) - z) ** 2).mean() + 0.5 * F.cross_entropy(ref(xm), y)
    loss.backward()
    with torch.no_grad():
        assert torch.allclose(m.net.weight, ref.weight - 0.1 * ref.weight.grad, atol=1e-7)
        assert torch.allclose(m.net.bias, ref.bias - 0.1 * ref.bias.grad, atol=1e-7)


def test_derpp_first_task_is_cross_entropy_alone_and_the_current_logits_are_not_a_target():
    buf = SharedBuffer(10, 2, headroom=10, num_tasks=2, logits_dim=2)
    buf.extend(rows([[1.0, 0.0]], [0], task=0, logits=[[9.0, -9.0]]))
    stats = make_method("derpp", identity_net(), steps=1, alpha=0.3, beta=0.5).update(0, buf)
    assert stats["penalty"] == 0.0 and stats["loss"] == pytest.approx(softplus(-1), abs=1e-6)


def test_derpp_draws_two_independent_memory_minibatches_with_its_generator():
    """memory_batch 1 of 2 past entries: the MSE row and the CE row are randperm draws of the seeded
    generator, in that order (the current batch, all of it, draws nothing)."""
    buf = SharedBuffer(10, 2, headroom=10, num_tasks=2, logits_dim=2)
    past = [[0.0, 2.0], [3.0, 0.0]]
    stored = [[1.0, 0.0], [0.0, -1.0]]
    acts = [0, 1]
    buf.extend(rows(past, acts, task=0, logits=stored))
    buf.extend(rows([[1.0, 0.0]], [0], task=1, logits=[[0.0, 0.0]]))
    seed = 3
    g = torch.Generator().manual_seed(seed)
    i, j = int(torch.randperm(2, generator=g)[0]), int(torch.randperm(2, generator=g)[0])
    lm = [past[i][c] for c in range(2)]
    mse = ((lm[0] - stored[i][0]) ** 2 + (lm[1] - stored[i][1]) ** 2) / 2
    lc = past[j]
    ce_mem = math.log(math.exp(lc[0]) + math.exp(lc[1])) - lc[acts[j]]
    stats = make_method("derpp", identity_net(), steps=1, alpha=0.2, beta=0.7, memory_batch=1, seed=seed).update(1, buf)
    assert stats["penalty"] == pytest.approx(0.2 * mse + 0.7 * ce_mem, abs=1e-6)


def test_derpp_refuses_a_buffer_without_logits_and_bad_weights():
    buf = SharedBuffer(10, 2, headroom=10)
    buf.extend(rows([[1.0, 0.0]], [0], task=0))
    with pytest.raises(ValueError, match="logits_dim"):
        make_method("derpp", identity_net()).update(0, buf)
    for kw in ({"alpha": -1.0}, {"beta": math.inf}, {"alpha": math.nan}):
        with pytest.raises(ValueError, match=rf"{next(iter(kw))}=.*expected a finite weight >= 0, i.e. in \[0, inf\)"):
            make_method("derpp", identity_net(), **kw)


# ---------------------------------------------------------------- the buffer's logits
def test_stored_logits_survive_a_shrink_on_their_own_rows_and_a_checkpoint():
    """B 3, 1, 2, 0 with logits (i, -i): capacity 2 keeps B 0 and 1, rows 1 and 3 in insertion order."""
    buf = SharedBuffer(2, 2, headroom=4, logits_dim=2)
    buf.extend(rows([[float(i), 0.0] for i in range(4)], [0] * 4, task=0, B=[3.0, 1.0, 2.0, 0.0],
                    logits=[[float(i), -float(i)] for i in range(4)]))
    assert buf.shrink() == 2
    e = buf.entries()
    assert e.get("seq").tolist() == [1, 3]
    assert e.get(LOGITS).tolist() == [[1.0, -1.0], [3.0, -3.0]]
    assert e.get("features")[:, 0].tolist() == [1.0, 3.0]
    data = io.BytesIO()
    torch.save(buf.state_dict(), data)
    data.seek(0)
    again = SharedBuffer(2, 2, headroom=4, logits_dim=2)
    again.load_state_dict(torch.load(data, weights_only=True))
    assert again.entries().get(LOGITS).tolist() == [[1.0, -1.0], [3.0, -3.0]]
    again.extend(rows([[9.0, 0.0]], [1], task=0, B=[0.5], logits=[[7.0, 7.0]]))  # and the next insertion
    again.shrink()
    assert again.entries().get(LOGITS).tolist() == [[3.0, -3.0], [7.0, 7.0]]


def test_buffer_logits_refusals():
    with pytest.raises(ValueError, match="key 'logits' given, but the buffer was made with logits_dim=None"):
        SharedBuffer(2, 2).extend(rows([[0.0, 0.0]], [0], task=0, logits=[[0.0, 0.0]]))
    with pytest.raises(ValueError, match="key 'logits' missing"):
        SharedBuffer(2, 2, logits_dim=2).extend(rows([[0.0, 0.0]], [0], task=0))
    with pytest.raises(ValueError, match=r"logits has shape \(1, 3\)"):
        SharedBuffer(2, 2, logits_dim=2).extend(rows([[0.0, 0.0]], [0], task=0, logits=[[0.0, 0.0, 0.0]]))
    with pytest.raises(ValueError, match="checkpoint logits_dim=None but this buffer has logits_dim=2"):
        SharedBuffer(2, 2, logits_dim=2).load_state_dict(SharedBuffer(2, 2).state_dict())
    assert LOGITS not in SharedBuffer(2, 2).entries().keys()  # the other methods' buffers hold none


# ---------------------------------------------------------------- LwF
def test_lwf_loss_is_ce_plus_lambda_kd_by_hand():
    """Frozen: W = I; trained on: W = 2I. State (1, 0), action 1: new logits (2, 0), old (1, 0).
    CE = log(1 + e^2); KD at T = 2: -sum_c softmax(old / 2)_c log softmax(new / 2)_c."""
    buf = SharedBuffer(10, 2, headroom=10, num_tasks=2)
    buf.extend(rows([[3.0, 3.0]], [0], task=0))  # a past task's entry: never read
    buf.extend(rows([[1.0, 0.0]], [1], task=1))
    m = make_method("lwf", identity_net(), steps=1, lwf_lambda=1.5, temperature=2.0)
    m.before_task(0, buf)
    assert m.frozen is None  # nothing to keep before a task was trained
    m.before_task(1, buf)  # the switch: the copy is W = I
    with torch.no_grad():
        m.net.weight.mul_(2)
    p_old = [math.exp(0.5) / (math.exp(0.5) + 1), 1 / (math.exp(0.5) + 1)]
    log_new = [1 - math.log(math.e + 1), -math.log(math.e + 1)]
    kd = -(p_old[0] * log_new[0] + p_old[1] * log_new[1])  # 0.6908...
    stats = m.update(1, buf)
    assert stats["ce"] == pytest.approx(softplus(2), abs=1e-6)
    assert stats["penalty"] == pytest.approx(1.5 * kd, abs=1e-6)
    assert stats["entries"] == 1.0 and stats["tasks"] == 1.0  # the current task's entry alone


def test_lwf_first_visit_is_cross_entropy_alone_and_the_copy_is_checkpointed():
    buf = SharedBuffer(10, 2, headroom=10, num_tasks=2)
    buf.extend(rows([[1.0, 0.0]], [0], task=0))
    buf.extend(rows([[0.0, 1.0]], [1], task=1))
    m = make_method("lwf", identity_net(), steps=2, lr=0.5)
    m.before_task(0, buf)
    assert m.update(0, buf)["penalty"] == 0.0
    m.before_task(1, buf)
    frozen = copy.deepcopy(m.frozen.state_dict())
    state = copy.deepcopy(m.state_dict())
    m.update(1, buf)
    again = make_method("lwf", identity_net(), steps=2, lr=0.5)
    again.load_state_dict(state)
    assert all(torch.equal(a, frozen[k]) for k, a in again.frozen.state_dict().items())
    again.update(1, buf)
    assert all(torch.equal(a, b) for a, b in zip(again.net.parameters(), m.net.parameters(), strict=True))


def test_lwf_refuses_bad_values():
    with pytest.raises(ValueError, match=r"lwf_lambda=-1.0: expected a finite number in \[0, inf\)"):
        make_method("lwf", identity_net(), lwf_lambda=-1.0)
    with pytest.raises(ValueError, match=r"temperature=0.0: expected a finite number in \(0, inf\)"):
        make_method("lwf", identity_net(), temperature=0.0)


# ---------------------------------------------------------------- GDumb
def test_gdumb_learns_nothing_from_the_stream_and_fits_a_fresh_net_on_the_memory_alone():
    buf = SharedBuffer(10, 2, headroom=10, num_tasks=2)
    buf.extend(rows([[1.0, 0.0], [0.0, 1.0]], [1, 0], task=0))
    buf.extend(rows([[1.0, 1.0]], [1], task=1))
    net = identity_net()
    m = make_method("gdumb", net, steps=5, fit_steps=3, lr=0.1, seed=7)
    for task in (0, 1, 1):
        stats = m.update(task, buf)
        assert stats["steps"] == 0.0
    assert torch.equal(net.weight, torch.eye(2)) and torch.equal(net.bias, torch.zeros(2))  # untouched

    with torch.no_grad():
        net.weight.fill_(42.0)  # what the stream net holds does not matter: the fit starts fresh
    m.before_test(buf)
    assert m.net is net  # re-initialised in place: the test actors read this net

    # the same fit written out: reset under init_seed(7, 0), three full-batch SGD steps on all 3 entries
    ref = torch.nn.Linear(2, 2)
    torch.manual_seed(init_seed(7, 0))
    ref.reset_parameters()
    x = torch.tensor([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    y = torch.tensor([1, 0, 1])
    for _ in range(3):
        ref.zero_grad()
        F.cross_entropy(ref(x), y).backward()
        with torch.no_grad():
            for p in ref.parameters():
                p -= 0.1 * p.grad
    assert torch.allclose(net.weight, ref.weight, atol=1e-7) and torch.allclose(net.bias, ref.bias, atol=1e-7)
    assert m.fits == 1 and m.num_steps == 3


def test_gdumb_with_an_empty_memory_tests_the_fresh_untrained_net_and_draws_a_new_one_per_fit():
    buf = SharedBuffer(10, 2, headroom=10)
    m = make_method("gdumb", identity_net(), fit_steps=3, seed=7)
    state = torch.random.get_rng_state()
    m.before_test(buf)
    assert torch.equal(torch.random.get_rng_state(), state)  # the global generator is untouched
    ref = torch.nn.Linear(2, 2)
    torch.manual_seed(init_seed(7, 0))
    ref.reset_parameters()
    assert torch.equal(m.net.weight, ref.weight) and m.num_steps == 0
    m.before_test(buf)
    torch.manual_seed(init_seed(7, 1))
    ref.reset_parameters()
    assert torch.equal(m.net.weight, ref.weight)


def test_gdumb_refuses_zero_steps():
    with pytest.raises(ValueError, match=r"fit_steps=0 \(gdumb.steps\): expected an int >= 1"):
        make_method("gdumb", identity_net(), fit_steps=0)
