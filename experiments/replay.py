"""``python -m experiments.replay``: ``trgo replay`` from a checkout (trgo_jax.study.replay; ``--help`` lists the options)."""

from trgo_jax.study import stop

if __name__ == "__main__":
    import sys

    stop.install("stopping after the current cell")  # before JAX starts: a signal while it starts would be lost

    from trgo_jax.study.replay import main

    sys.exit(main())
