"""A malformed command line is one line on stderr, naming the option, and exit status 2."""

import subprocess
import sys

import pytest


@pytest.mark.parametrize("argv, names", [
    (["replay", "m.npz", "log.csv", "--tolerance", "abc"], "--tolerance"),
    (["replay", "m.npz"], "LOG"),
    (["replay", "m.npz", "log.csv", "--no-such-option"], "--no-such-option"),
    (["benchmark", "--repeats", "x"], "--repeats"),
    (["no-such-command"], "no-such-command"),
    ([], "command"),
])
def test_a_usage_error_is_one_line_and_exit_2(argv, names, tmp_path):
    run = subprocess.run([sys.executable, "-m", "skautomata", *argv], capture_output=True,
                         text=True, cwd=tmp_path, timeout=120)
    assert run.returncode == 2
    lines = run.stderr.splitlines()
    assert len(lines) == 1, run.stderr
    assert lines[0].startswith("skautomata") and "error:" in lines[0] and names in lines[0]
    assert "--help" in lines[0]
    assert list(tmp_path.iterdir()) == []          # nothing written
