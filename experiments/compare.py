"""``python -m experiments.compare``: ``trgo compare`` from a checkout (trgo_jax.study.analyse.compare; ``--help`` lists the options)."""

from trgo_jax.study.run import stop

if __name__ == "__main__":
    import sys

    stop.install()  # before JAX starts: a signal while it starts would be lost

    from trgo_jax.study.analyse.compare import main

    sys.exit(main())
