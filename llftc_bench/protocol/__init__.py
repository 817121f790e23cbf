"""The protocols of the paper (section 3.4): what a run does, in which order, and what it yields.

Owns the test plan of a ``--method`` name (:mod:`~llftc_bench.protocol.plan`: learning
rules vs the ``pi_only``/``random`` baselines, and which policies are tested), the test
policies' actors by name (:mod:`~llftc_bench.protocol.policies`), the
schedule of train and test steps and the test-row identities
(:mod:`~llftc_bench.protocol.schedule`), the trainer loop (:mod:`~llftc_bench.protocol.trainer`),
simulator-fault checks (:mod:`~llftc_bench.protocol.faults`), the split of run seeds into test
and validation seeds (:mod:`~llftc_bench.protocol.seeds`) and the run's results as typed
records with the one reader and writer of ``results.json`` (:mod:`~llftc_bench.protocol.results`).
May import ``sim``, ``env``, ``llftc``, ``agents``, ``methods`` and ``evaluation``; never
``outputs``, ``cli`` or ``config`` (the trainer reports through callbacks).
"""
