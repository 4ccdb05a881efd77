"""The ``flexilc`` command, called in this process or started as a child process."""

import contextlib
import io
import subprocess
import sys


def cli_result(capsys, *args) -> subprocess.CompletedProcess:
    """Run the console entry point ``flexilc args...`` in this process (real Typer and Hydra, without the
    child process's imports); its exit status, stdout and stderr as ``subprocess.run`` gives them.
    ``capsys`` is pytest's fixture, or None outside a test function (a module fixture): the output is
    then caught by redirecting sys.stdout and sys.stderr."""
    from flexilc.cli.app import main

    argv = sys.argv
    sys.argv = ["flexilc", *map(str, args)]
    if capsys is not None:
        capsys.readouterr()  # what the test printed before
    out, err = io.StringIO(), io.StringIO()
    try:
        with contextlib.ExitStack() as stack:
            if capsys is None:
                stack.enter_context(contextlib.redirect_stdout(out))
                stack.enter_context(contextlib.redirect_stderr(err))
            main()
        code = 0
    except SystemExit as exc:
        code = exc.code or 0
    finally:
        sys.argv = argv
    if capsys is not None:
        caught = capsys.readouterr()
        out.write(caught.out)
        err.write(caught.err)
    return subprocess.CompletedProcess(sys.argv, code, out.getvalue(), err.getvalue())


def cli(capsys, *args) -> tuple[int, str]:
    """:func:`cli_result` as (exit status, stderr)."""
    res = cli_result(capsys, *args)
    return res.returncode, res.stderr


def start(*args, cwd=None) -> subprocess.Popen:
    """Start ``flexilc run args...`` as a child process, its stdout and stderr piped as text."""
    return subprocess.Popen(["flexilc", "run", *args], cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
