"""Running a study into its run folder: the sweep (``sweep``), which units a shard runs and how
concurrently (``scheduler``), the engine of evaluators, algorithms, initial populations and
compiled generations (``runner``), one unit from start to finish (``unit``), its per-generation
records (``records``) and checkpoints (``checkpoint``), what it streams to Rerun (``stream``),
and graceful stop on signals (``stop``). It builds on ``core`` and never reaches ``analyse``:
the report at a sweep's end is the command layer's (trgo_jax.cli).
"""
