"""Acting in an environment: the policies that choose actions and the episode loop.

Owns every acting policy, each with one home: :mod:`~llftc_bench.agents.actors` (pi
exploring or tested alone, greedy pi_theta, uniformly random valid actions, and the cost B
of an executed pair), :mod:`~llftc_bench.agents.lookahead` (the LLfTC test policy of the
paper's Eq. 4: simulate pi's and pi_theta's candidates, execute the best) and
:mod:`~llftc_bench.agents.rollout` (one episode: :func:`~llftc_bench.agents.rollout.run_episode`,
its executed pairs as :class:`~llftc_bench.agents.rollout.Pair` records, and loop erasure).
An actor is no learning rule: pi_theta is trained in ``methods``. May import ``sim``,
``env`` and ``llftc`` only.
"""
