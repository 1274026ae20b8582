"""`growcli batch`: many variants of one recipe (seeds x sweep points), locally, on Dask or a farm.

A batch is a plan of variants, numbered 0 ... n-1. Variant ``k`` takes sweep point ``k % P`` (of
the recipe's ``P`` sweep points, 1 without a sweep) and replica ``k // P``, and its seed is drawn
from the stream ``variant`` (``k``) of ``(recipe sha256, batch seed)`` (growcli/streams.py): a variant
depends on nothing but the recipe, the batch seed and its own number, so it is the same run alone
(``--only k``), in any batch that contains it, on any executor and any number of workers.

Layout of ``DIR/<name>/``::

    v0000/ ... v0019/        one run folder per variant (the files of ``growcli run``)
    batch.jsonl              one JSON line per finished attempt (appended atomically)
    batch_summary.json       the state of every variant of the plan (rewritten atomically)
    contact_sheet.png        every variant's preview, labelled with its number and seed
    .batch.lock              held while a shard rebuilds the summary, sheet and stage from the journal

A rerun skips variants whose record says done and whose files still have the recorded sizes and
SHA-256, resumes interrupted ones from their checkpoint, and redoes the rest. A worker that dies
(killed process) has its variant retried once, then reported failed. Exit codes: 0 all selected
variants done, 2 bad recipe or usage, 3 some variants failed (reasons listed), 130 interrupted (143 on SIGTERM).

The package: the plan of variants and their seeds (:mod:`.plan`), the batch folder's journal, the
state it gives each variant, the summary and the contact sheet (:mod:`.records`), one variant grown
in a worker and the executors that run them (:mod:`.workers`, a local pool or Dask), and the command
that ties them (:mod:`.command`).
"""
