"""``python -m experiments.sweep``: ``trgo sweep`` from a checkout (trgo_jax.cli.sweep; ``--help`` lists the options)."""

from trgo_jax.study.run import stop

if __name__ == "__main__":
    import sys

    stop.install()  # before JAX starts: a signal while it starts would be lost

    from trgo_jax.cli import sweep

    sys.exit(sweep())
