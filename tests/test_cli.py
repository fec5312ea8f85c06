"""The ``trgo`` command's dispatch: usage, unknown commands, and each command's own --help
(the installed console script; the commands' runs are tested in test_faults.py)."""

import subprocess
import sys
from pathlib import Path

import pytest

from trgo_jax import cli

TRGO = Path(sys.executable).with_name("trgo")


def test_usage_lists_every_command(capsys):
    assert cli.main(["--help"]) == 0
    out = capsys.readouterr().out
    assert all(f"  {name}" in out for name in ("sweep", "report", "replay", "compare"))
    assert cli.main([]) == 2  # no command: the usage, and a failing status for scripts


def test_an_unknown_command_names_the_allowed_ones(capsys):
    assert cli.main(["swep"]) == 2
    err = capsys.readouterr().err
    assert "unknown command 'swep'; allowed: sweep, report, replay, compare" in err


@pytest.mark.parametrize("command, words", [("sweep", "--time-limit"), ("report", "run_dir"),
                                            ("replay", "--screenshot"), ("compare", "--out")])
def test_each_command_has_its_help_from_another_directory(tmp_path, command, words):
    out = subprocess.run([str(TRGO), command, "--help"], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert f"usage: trgo {command}" in out.stdout and words in out.stdout


def test_sweep_help_lists_the_built_in_configs(tmp_path):
    out = subprocess.run([str(TRGO), "sweep", "--help"], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert "demo" in out.stdout and "paper" in out.stdout and "quick" in out.stdout
