"""Run the growcli CLI in a child process and read that child's own peak memory."""

from __future__ import annotations

import subprocess
import sys

# The child reports its own peak RSS, VmHWM of its address space: getrusage's ru_maxrss would not do
# (RUSAGE_CHILDREN in the test process counts every earlier child of the session, and a child's
# RUSAGE_SELF starts from the test process's own size, which fork copies and exec keeps).
_CHILD = ("import re, sys\nfrom growcli.cli import main\ncode = main(sys.argv[1:])\n"
          "kib = re.search(r'VmHWM:\\s+(\\d+) kB', open('/proc/self/status').read())[1]\n"
          "print(f'MAXRSS_KIB {kib}', file=sys.stderr)\n"
          "sys.exit(code)\n")


def run_cli(*args: str, timeout: float = 120) -> tuple[subprocess.CompletedProcess, int]:
    """``growcli ARGS`` in a new interpreter; returns the finished process (stderr without the
    report line) and its peak resident memory in KiB."""
    done = subprocess.run([sys.executable, "-c", _CHILD, *args], capture_output=True, text=True, timeout=timeout)
    lines = done.stderr.splitlines()
    rss = int(lines[-1].split()[1]) if lines and lines[-1].startswith("MAXRSS_KIB ") else -1
    done.stderr = "\n".join(lines[:-1] if rss >= 0 else lines) + "\n"
    return done, rss
