"""What a run leaves on disk and in wandb, apart from ``results.json`` itself.

Owns the run folder (:mod:`~llftc_bench.outputs.run_folder`: what a run writes there,
``--overwrite``, trimming scalars on resume), checkpoints (:mod:`~llftc_bench.outputs.checkpoint`:
``checkpoint.pt`` with ``results.json`` written through :mod:`llftc_bench.protocol.results`,
read back as plain data only), the run folder's one-writer lock (:mod:`~llftc_bench.outputs.lock`),
the CSV/wandb logger (:mod:`~llftc_bench.outputs.loggers`) and head-camera videos
(:mod:`~llftc_bench.outputs.video`). May import every layer below it (``sim`` to
``protocol`` and ``evaluation``); not ``cli`` or ``config``.
"""
