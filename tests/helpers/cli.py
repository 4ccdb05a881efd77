"""The ``flexilc`` command, called in this process or started as a child process."""

import subprocess
import sys


def cli(capsys, *args) -> tuple[int, str]:
    """Run the console entry point ``flexilc args...`` in this process; (exit status, stderr)."""
    from flexilc.cli.app import main

    argv = sys.argv
    sys.argv = ["flexilc", *map(str, args)]
    try:
        main()
        code = 0
    except SystemExit as exc:
        code = exc.code or 0
    finally:
        sys.argv = argv
    return code, capsys.readouterr().err


def start(*args, cwd=None) -> subprocess.Popen:
    """Start ``flexilc run args...`` as a child process, its stdout and stderr piped as text."""
    return subprocess.Popen(["flexilc", "run", *args], cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
