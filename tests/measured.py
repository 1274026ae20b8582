"""Run the growcli CLI in a child process and read that child's own peak memory."""

from __future__ import annotations

import subprocess
import sys

# The child reports its own peak RSS, VmHWM of its address space: getrusage's ru_maxrss would not do
# (RUSAGE_CHILDREN in the test process counts every earlier child of the session, and a child's
# RUSAGE_SELF starts from the test process's own size, which fork copies and exec keeps).
_CHILD = ("import re, sys, time\nfrom growcli.cli import main\ncode = main(sys.argv[1:])\n"
          "kib = re.search(r'VmHWM:\\s+(\\d+) kB', open('/proc/self/status').read())[1]\n"
          "print(f'MAXRSS_KIB {kib} CPU_S {time.process_time()}', file=sys.stderr)\n"
          "sys.exit(code)\n")


def run_cli(*args: str, timeout: float = 120, preexec_fn=None) -> tuple[subprocess.CompletedProcess, int]:
    """``growcli ARGS`` in a new interpreter; returns the finished process (stderr without the
    report line) and its peak resident memory in KiB; ``preexec_fn`` runs in the child before it
    starts, as for subprocess. The process's ``cpu_seconds`` is the CPU time
    the child spent, start-up included: work done, which the machine's load does not change (its
    wall time would)."""
    done = subprocess.run([sys.executable, "-c", _CHILD, *args], capture_output=True, text=True, timeout=timeout,
                          preexec_fn=preexec_fn)
    lines = done.stderr.splitlines()
    report = lines[-1].split() if lines and lines[-1].startswith("MAXRSS_KIB ") else None
    rss = int(report[1]) if report else -1
    done.cpu_seconds = float(report[3]) if report else float("nan")
    done.stderr = "\n".join(lines[:-1] if report else lines) + "\n"
    return done, rss


# Many command lines in one child, each with its own stderr, exit code, CPU time and peak memory:
# writing 5 to /proc/self/clear_refs resets VmHWM to the current resident size (Linux >= 4.0), so
# each command's peak is its own, on top of what the interpreter already holds.
# growcli.recipe is imported up front: growcli.cli imports it on first use (its signal handler comes
# first), and that one-off library import is not a command's own memory.
_MANY = ("import contextlib, io, json, re, sys, time\nfrom growcli.cli import main\nimport growcli.recipe\n"
         "def hwm():\n    return int(re.search(r'VmHWM:\\s+(\\d+) kB', open('/proc/self/status').read())[1])\n"
         "for line in sys.stdin:\n    argv = json.loads(line)\n"
         "    open('/proc/self/clear_refs', 'w').write('5')\n"
         "    base = hwm()\n    err, out = io.StringIO(), io.StringIO()\n    t0 = time.process_time()\n"
         "    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):\n"
         "        try:\n            code = main(argv)\n        except BaseException as e:\n"
         "            code = f'raised {type(e).__name__}: {e}'\n"
         "    print(json.dumps({'argv': argv, 'code': code, 'stderr': err.getvalue(), 'stdout': out.getvalue(),\n"
         "                      'cpu_seconds': time.process_time() - t0, 'peak_kib': hwm(), 'base_kib': base}), flush=True)\n")


def run_many(commands: list[list[str]], timeout: float = 600, preexec_fn=None) -> list[dict]:
    """Each of ``commands`` (growcli argument lists) run by ``growcli.cli.main`` in one new
    interpreter, in order. Returns per command: ``code``, ``stderr``, ``stdout``, ``cpu_seconds`` (the
    CPU time it took, which the machine's load does not change),
    ``peak_kib`` (the process's peak resident memory during that command) and ``base_kib`` (its
    resident memory when the command started). ``preexec_fn`` runs in the child before it starts."""
    import json

    feed = "".join(json.dumps(c) + "\n" for c in commands)
    done = subprocess.run([sys.executable, "-c", _MANY], input=feed, capture_output=True, text=True, timeout=timeout,
                          preexec_fn=preexec_fn)
    results = [json.loads(x) for x in done.stdout.splitlines() if x.startswith("{")]
    assert len(results) == len(commands), done.stderr[-2000:]
    return results
