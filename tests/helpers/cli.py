"""The ``flexilc`` command, called in this process or started as a child process."""

import subprocess
import sys


def cli_result(capsys, *args) -> subprocess.CompletedProcess:
    """Run the console entry point ``flexilc args...`` in this process (real Typer and Hydra, without the
    child process's imports); its exit status, stdout and stderr as ``subprocess.run`` gives them."""
    from flexilc.cli.app import main

    argv = sys.argv
    sys.argv = ["flexilc", *map(str, args)]
    capsys.readouterr()  # what the test printed before
    try:
        main()
        code = 0
    except SystemExit as exc:
        code = exc.code or 0
    finally:
        sys.argv = argv
    out = capsys.readouterr()
    return subprocess.CompletedProcess(sys.argv, code, out.out, out.err)


def cli(capsys, *args) -> tuple[int, str]:
    """:func:`cli_result` as (exit status, stderr)."""
    res = cli_result(capsys, *args)
    return res.returncode, res.stderr


def start(*args, cwd=None) -> subprocess.Popen:
    """Start ``flexilc run args...`` as a child process, its stdout and stderr piped as text."""
    return subprocess.Popen(["flexilc", "run", *args], cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
