"""A Tr-GO study as a library: terrains x algorithms x initial-population strategies x seeds, run
into a run folder and analysed from it (docs/experiments.md), in three parts that import one way:

- ``core``: what both sides build on: the config (schema, validation, files), the grid of units
  and cells, the run folder (layout, recorded config, checksums and quarantine, locks), the
  typed ``Cell`` with its reader and writer, provenance and throughput records;
- ``run``: computing a study into its run folder (JAX): the sweep, the scheduler, the engine, one
  unit's generation loop, checkpoints, per-generation records, Rerun streaming, graceful stop;
- ``analyse``: the report, compare and publish, and the statistics they rest on; nothing it
  imports imports JAX.

``core`` imports neither of the others, and ``run`` and ``analyse`` never reach each other
(tests/test_architecture.py); the command layer, ``trgo_jax.cli``, joins them: ``trgo sweep``
computes and then writes the report.
"""
