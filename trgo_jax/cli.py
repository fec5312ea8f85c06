"""The ``trgo`` command: ``trgo sweep | report | replay | compare | publish``, from any directory.

    trgo sweep                          # the built-in demo study (minutes on a laptop CPU)
    trgo sweep --config paper --backend mjx
    trgo report runs/demo               # rebuild a run folder's summary, plots and report
    trgo replay runs/demo --rerun save:demo.rrd
    trgo compare runs/a runs/b
    trgo publish runs/demo docs/results/demo   # the compact results a repository keeps

``trgo COMMAND --help`` lists each command's options. Signal handlers are installed before JAX is
imported (trgo_jax.study.run.stop), so Ctrl-C stops gracefully from the first line on.

This is the layer that both runs and analyses: ``trgo sweep`` computes (trgo_jax.study.run.sweep)
and then writes the report (trgo_jax.study.analyse.report) while the run folder is still locked;
``trgo report`` and ``trgo sweep --report-only`` rebuild a report alike, without JAX.
"""

from __future__ import annotations

import sys

COMMANDS = {
    "sweep": "run a study (terrains x algorithms x strategies x seeds) into a run folder, then report",
    "report": "rebuild summary.csv, plots/ and report.md of a run folder from its finished cells",
    "replay": "replay a run folder's stored results into Rerun",
    "compare": "compare two run folders of one protocol, group by group",
    "publish": "copy a run folder's results in compact form (JSON, report) into a folder to commit",
}


def _usage() -> str:
    width = max(map(len, COMMANDS))
    lines = ["usage: trgo COMMAND [options]   (trgo COMMAND --help for its options)", "", "commands:"]
    return "\n".join(lines + [f"  {name:<{width}}  {what}" for name, what in COMMANDS.items()])


def main(argv: list[str] | None = None) -> int:
    from trgo_jax.study.run import stop

    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv or argv[0] in ("-h", "--help"):
        print(_usage())
        return 0 if argv else 2
    command, rest = argv[0], argv[1:]
    if command not in COMMANDS:
        print(f"error: unknown command {command!r}; allowed: {', '.join(COMMANDS)}\n\n{_usage()}", file=sys.stderr)
        return 2
    # the handlers go in before the command imports JAX (and come out after it, for callers in-process)
    with stop.handling("stopping after the current cell" if command == "replay" else None):
        if command == "sweep":
            run = sweep
        elif command == "report":
            run = report
        elif command == "replay":
            from trgo_jax.viz.replay import main as run
        elif command == "publish":
            from trgo_jax.study.analyse.publish import main as run
        else:
            from trgo_jax.study.analyse.compare import main as run
        return run(rest)


def sweep(argv: list[str] | None = None) -> int:
    """``trgo sweep``: the study computed into its run folder, then its report written there;
    ``--report-only``: the report alone, as ``trgo report`` writes it."""
    from trgo_jax.study.analyse import report as study_report
    from trgo_jax.study.core.schema import ConfigError
    from trgo_jax.study.run import sweep as study_sweep

    args = study_sweep.build_parser().parse_args(argv)
    if not args.report_only:
        return study_sweep.main(argv, then=lambda run, cfg: study_report.write_and_say(run.root, cfg))
    try:
        study_sweep.check_flags(args)
        if args.seeds is not None:
            raise ConfigError(study_sweep.SEEDS_ALONE)
        ignored = study_sweep.computing_flags(args)
        if ignored:
            raise ConfigError(f"--report-only rebuilds the report from the finished cells and computes nothing, so "
                              f"{', '.join(ignored)} would have no effect; leave {'it' if len(ignored) == 1 else 'them'} "
                              "out (trgo replay RUN --rerun MODE streams a finished run to Rerun)")
    except ConfigError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    return _report(study_report.rebuild, args.out, args.config)


def report(argv: list[str] | None = None) -> int:
    """``trgo report RUN``: the run folder's report rebuilt from its finished cells, without JAX."""
    from trgo_jax.study.analyse import report as study_report

    return _report(study_report.main, argv)


def _report(fn, *args) -> int:
    """A report command under the report's stop message: a first signal lets the report finish."""
    from trgo_jax.study.run import stop
    from trgo_jax.study.run.sweep import REPORT_MESSAGE, stopped_before_work

    with stop.handling(REPORT_MESSAGE):
        return stopped_before_work() if stop.requested() else fn(*args)


if __name__ == "__main__":
    sys.exit(main())
