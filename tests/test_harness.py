"""The suite's own machinery in tests/conftest.py, run on a throwaway test file in a child pytest,
serially and on two pytest-xdist workers as `make test` runs it: in CI a skip fails, naming its
reason; `--cpu-durations` lists every test and the total; tests sharing a module fixture run on
one worker, which computes it once."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent

THROWAWAY = '''
import os
import pytest

def log(line):
    with open(os.environ["HARNESS_LOG"], "a") as f:
        f.write(line + "\\n")

@pytest.fixture(scope="module")
def grown():
    log("fixture")

def test_one(grown):
    log(f"one {os.environ.get('PYTEST_XDIST_WORKER')}")

def test_two(grown):
    log(f"two {os.environ.get('PYTEST_XDIST_WORKER')}")

def test_skips():
    pytest.skip("no such tool")

@pytest.mark.parametrize("i", range(4))
def test_many(i):
    pass
'''


def _pytest(tmp_path: Path, *args: str, ci: bool) -> tuple[int, str, list[str]]:
    shutil.copy(HERE / "conftest.py", tmp_path / "conftest.py")
    (tmp_path / "test_throwaway.py").write_text(THROWAWAY)
    log = tmp_path / "log"
    log.unlink(missing_ok=True)
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTEST_", "CI"))}
    env.update(HARNESS_LOG=str(log), **({"CI": "true"} if ci else {}))
    proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "--cpu-durations=0",
                           *args, str(tmp_path)], cwd=tmp_path, env=env, capture_output=True, text=True,
                          timeout=300)
    return proc.returncode, proc.stdout + proc.stderr, log.read_text().splitlines()


def test_on_two_workers_in_ci_a_skip_fails_and_every_test_is_timed(tmp_path):
    code, out, log = _pytest(tmp_path, "-n", "2", "--dist", "loadgroup", ci=True)
    assert code == 1, out
    assert "FAILED test_throwaway.py::test_skips - skipped in CI (Skipped: no such tool)" in out, out
    assert "1 failed, 6 passed" in out, out
    for name in ("test_one", "test_two", "test_skips", *(f"test_many[{i}]" for i in range(4))):
        assert f"  test_throwaway.py::{name}\n" in out, out
    assert "total over 7 tests" in out and "(2 workers and the controller)" in out, out
    # the module fixture's two tests ran on one worker, which grew it once
    assert log.count("fixture") == 1, log
    (one,), (two,) = ([ln.split()[1] for ln in log if ln.startswith(t)] for t in ("one", "two"))
    assert one == two and one.startswith("gw"), log


def test_serially_outside_ci_a_skip_stays_a_skip(tmp_path):
    code, out, log = _pytest(tmp_path, ci=False)
    assert code == 0, out
    assert "6 passed, 1 skipped" in out, out
    assert "total over 7 tests" in out and "workers" not in out, out
    assert log == ["fixture", "one None", "two None"], log
