"""The study from a checkout: ``python -m experiments.sweep | replay | compare`` (the ``trgo``
command's entry points, trgo_jax.study), the built-in configs (``configs/``, installed with the
package as ``trgo_jax.config_data``) and results (``results/``)."""
