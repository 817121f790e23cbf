"""The paper's pieces (LLfTC, "Lifelong Learning for Mobile Robot Task Completion",
sections 3.3-4.1), one noun per module. It imports :mod:`llftc_bench.sim` and
:mod:`llftc_bench.env` and no other ``llftc_bench`` package.

- :mod:`.diff`: diff(s1, s2), Eq. 1
- :mod:`.optimality`: the goal state and B(s, a), Eq. 2, as a cost (lower is better)
- :mod:`.features`: pi_theta's input vector from a state (feature sets ``paper``, ``default``, ``gaze``)
- :mod:`.policy_net`: pi_theta, the MLP of Table 1
- :mod:`.policy_module`: pi_theta as a TorchRL policy (``TensorDictModule`` s; its keys)
- :mod:`.initial_policy`: the initial policy pi (``rrt`` from the text, ``random`` from the code)
- :mod:`.buffer`: the shared replay buffer of (s, a) entries ranked by B (section 3.4)
"""
