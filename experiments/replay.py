"""``python -m experiments.replay``: ``trgo replay`` from a checkout (trgo_jax.viz.replay; ``--help`` lists the options)."""

from trgo_jax.study.run import stop

if __name__ == "__main__":
    import sys

    stop.install("stopping after the current cell")  # before JAX starts: a signal while it starts would be lost

    from trgo_jax.viz.replay import main

    sys.exit(main())
