"""`growcli batch`: plans, seeds, sweeps, executors (local pool, Dask), resume and kills."""

import errno
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from growcli.batch import command, workers
from growcli.batch.plan import make_plan, variant_seed
from growcli.batch.records import contact_sheet, read_records, verify_files
from growcli import streams
from growcli.output import state as io
from growcli.output import meshfile
from growcli.cli import build_parser, main
from growcli.recipe import RecipeError, load_family

RECIPE = """\
name: tiny
seed: 3
mesh: {shape: icosphere, radius: 1.0, edge: 0.35}
material: {thickness: 0.03, pressure: 0.01}
time: {duration: 0.4, step: 0.2, frames: {every: 0.2}}
tools:
  - spot: {name: tip, at: {apex: [0, 0, 1]}, radius: 0.9, kernel: smooth, growth: {d1: 1.6, d2: 1.6}}
output: {formats: [ply], preview: {size: 32}}
"""

SWEEP = """\
sweep:
  grid:
    material.pressure: [0.0, 0.02]
    tools.0.spot.radius: [0.5, 0.7, 0.9]
  list:
    - {material.thickness: 0.03}
    - {material.thickness: 0.04, solver.substeps: 2}
  random:
    samples: 3
    seed: 5
    fields:
      material.young: {loguniform: [0.5, 2.0]}
      remesh.every: {integers: [1, 3]}
      material.bending: {choice: [hinge, mean_curvature]}
"""

# Files whose bytes hold times or command lines: compared by presence only.
VOLATILE = {"manifest.json", "batch.jsonl", "batch_summary.json"}


def write(tmp_path, text=RECIPE, name="tiny.yaml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def batch(recipe, out, *extra):
    return main(["batch", str(recipe), "-o", str(out), "--quiet", *extra])


def hooked(*argv: str) -> int:
    """``growcli batch ARGV`` with :func:`fault_hook` in every worker."""
    return command.batch_command(build_parser().parse_args(["batch", *argv]), worker_hook=fault_hook)


def snapshot(root: Path) -> dict[str, bytes | None]:
    """Every file under ``root``: its bytes, or None for files that record times."""
    return {p.relative_to(root).as_posix(): (None if p.name in VOLATILE else p.read_bytes())
            for p in sorted(root.rglob("*")) if p.is_file()}


def fault_hook(task):
    """Run in the worker before each attempt (``batch_command``'s ``worker_hook``).

    GROWCLI_TEST_ENOSPC=k makes every file variant k writes fail with ENOSPC.
    GROWCLI_TEST_KILL=k:n:DIR kills the worker process (SIGKILL) right after variant k's first
    checkpoint, on its first n attempts (counted with marker files in DIR, so that it works
    whatever the executor). GROWCLI_TEST_SLOW=s sleeps s seconds after every checkpoint.
    """
    real = io.save_checkpoint
    kill = os.environ.get("GROWCLI_TEST_KILL")
    slow = float(os.environ.get("GROWCLI_TEST_SLOW", "0"))
    if kill:
        index, upto, marks = kill.split(":", 2)
        n = len(list(Path(marks).glob(f"killed-{index}-*")))
        if task.index == int(index) and n < int(upto):
            def killed(*a, **k):
                real(*a, **k)
                (Path(marks) / f"killed-{index}-{n}").touch()
                os.kill(os.getpid(), signal.SIGKILL)

            io.save_checkpoint = killed
            return
    full = os.environ.get("GROWCLI_TEST_ENOSPC")
    if full is not None and task.index == int(full):  # this variant's writes find the disk full
        real_replace = os.replace

        def replace(src, dst, *a, **k):
            if str(dst).startswith(task.folder):
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(dst))
            return real_replace(src, dst, *a, **k)

        os.replace = replace
    if slow:
        def slowed(*a, **k):
            real(*a, **k)
            time.sleep(slow)

        io.save_checkpoint = slowed


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """An uninterrupted batch of 3 on one local worker."""
    tmp = tmp_path_factory.mktemp("ref")
    recipe = write(tmp)
    assert batch(recipe, tmp / "out", "--variants", "3", "--workers", "1") == 0
    return recipe, tmp / "out" / "tiny"


# ------------------------------------------------------------------------------------------------
# Plan and seeds


def test_variant_seeds_come_from_recipe_hash_batch_seed_and_index_only():
    sha = "ab" * 32
    seeds = [variant_seed(sha, 7, k) for k in range(100)]
    assert len(set(seeds)) == 100 and all(0 <= s < 2**63 for s in seeds)
    np.random.seed(123)  # global state plays no part
    assert variant_seed(sha, 7, 17) == seeds[17]
    assert variant_seed(sha, 8, 17) != seeds[17]
    assert variant_seed("cd" * 32, 7, 17) != seeds[17]
    # the batch's stream "variant" (growcli/streams.py), sub-stream k, of (recipe hash, batch seed)
    ss = np.random.SeedSequence(entropy=(int(sha, 16), 7), spawn_key=(streams.key("variant"), 17))
    assert seeds[17] == int(ss.generate_state(1, np.uint64)[0]) >> 1


def test_dry_run_prints_the_plan_and_runs_nothing(tmp_path, capsys):
    recipe = write(tmp_path, RECIPE + "sweep:\n  grid:\n    material.pressure: [0.0, 0.02]\n")
    out = tmp_path / "out"
    assert main(["batch", str(recipe), "--variants", "2", "-o", str(out), "--dry-run", "--seed", "11"]) == 0
    text = capsys.readouterr().out
    assert not out.exists()
    family = load_family(recipe)
    sha = family.base.sha256
    assert "4 variants (2 sweep points x 2 seeds)" in text and sha in text and "batch seed 11" in text
    lines = [x for x in text.splitlines() if x.startswith("  v")]
    assert [x.split()[0] for x in lines] == ["v0000", "v0001", "v0002", "v0003"]
    for k, line in enumerate(lines):
        assert f"seed {variant_seed(sha, 11, k)} " in line
        assert f"{out / 'tiny' / f'v{k:04d}'}/" in line
        assert "missing" in line
    # point k % 2: the pressure differs from the recipe's 0.01 either way
    assert "material.pressure=0.0" in lines[0] and "material.pressure=0.02" in lines[1]
    assert "material.pressure=0.0" in lines[2] and "material.pressure=0.02" in lines[3]


def test_only_and_shards_select_variants(tmp_path, capsys, monkeypatch):
    recipe = write(tmp_path)

    def planned(*extra, env=None):
        monkeypatch.delenv("SLURM_ARRAY_TASK_ID", raising=False)
        monkeypatch.delenv("SLURM_ARRAY_TASK_COUNT", raising=False)
        for k, v in (env or {}).items():
            monkeypatch.setenv(k, v)
        assert main(["batch", str(recipe), "--variants", "10", "-o", str(tmp_path), "--dry-run", *extra]) == 0
        return [x.split()[0] for x in capsys.readouterr().out.splitlines() if x.startswith("  v")]

    assert planned("--only", "7") == ["v0007"]
    assert planned("--only", "1,3,5-6") == ["v0001", "v0003", "v0005", "v0006"]
    shards = [planned("--shard", f"{i}/3") for i in range(3)]
    assert sorted(v for shard in shards for v in shard) == [f"v{k:04d}" for k in range(10)] and shards[1] == ["v0001", "v0004", "v0007"]
    assert planned(env={"SLURM_ARRAY_TASK_ID": "1", "SLURM_ARRAY_TASK_COUNT": "3"}) == shards[1]
    assert planned(env={"SLURM_ARRAY_TASK_ID": "2", "SLURM_ARRAY_TASK_COUNT": "3", "SLURM_ARRAY_TASK_MIN": "1"}) == shards[1]


@pytest.mark.parametrize("extra, message", [
    (["--only", "10"], "variant 10 does not exist"),
    (["--only", "3-1"], "ends before it starts"),
    (["--shard", "3/3"], "expected 0 <= i < N"),
    (["--shard", "x"], "expected i/N"),
    (["--variants", "0"], "expected at least 1"),
    (["--scheduler", "slurm"], "expected local, dask-local or dask://HOST:PORT"),
])
def test_bad_options_exit_2_without_traceback(tmp_path, capsys, extra, message):
    recipe = write(tmp_path)
    args = ["batch", str(recipe), "-o", str(tmp_path), "--dry-run", *extra]
    if "--variants" not in extra:
        args += ["--variants", "10"]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


# ------------------------------------------------------------------------------------------------
# Sweeps


def test_sweep_grid_list_random_expand_as_a_product(tmp_path):
    family = load_family(write(tmp_path, RECIPE + SWEEP))
    points = [dict(p.values) for p in family.points]
    assert len(points) == 2 * 3 * 2 * 3
    # grid (last field fastest), then list, then random, the last block varying fastest
    assert [p["material.pressure"] for p in points[:18]] == [0.0] * 18
    assert [p["tools.0.spot.radius"] for p in points[:18:6]] == [0.5, 0.7, 0.9]
    assert [p["material.thickness"] for p in points[:6]] == [0.03] * 3 + [0.04] * 3
    assert "solver.substeps" not in points[0] and points[3]["solver.substeps"] == 2
    samples = [(p["material.young"], p["remesh.every"], p["material.bending"]) for p in points[:3]]
    assert samples == [(p["material.young"], p["remesh.every"], p["material.bending"]) for p in points[3:6]]
    assert len({s[0] for s in samples}) == 3
    for young, every, bending in samples:
        assert 0.5 <= young <= 2.0 and every in (1, 2, 3) and bending in ("hinge", "mean_curvature")
    # seeded: the same again; another sweep seed gives other samples
    again = load_family(write(tmp_path, RECIPE + SWEEP, "again.yaml"))
    assert [p.values for p in again.points] == [p.values for p in family.points]
    other = load_family(write(tmp_path, RECIPE + SWEEP.replace("seed: 5", "seed: 6"), "other.yaml"))
    assert other.points[0].values != family.points[0].values
    # a variant's recipe carries its point and seed, and says how to redo it with --set
    r = family.variant(21, 99)  # grid 3 (0.02, 0.5), list 1, sample 0
    assert r.seed == 99 and r.material.pressure == 0.02 and r.tools[0].spot.radius == 0.5
    assert r.material.thickness == 0.04 and r.solver.substeps == 2 and r.material.young == points[21]["material.young"]
    assert "seed=99" in r.overrides and "material.thickness=0.04" in r.overrides


def test_variants_cycle_through_the_sweep_points(tmp_path):
    family = load_family(write(tmp_path, RECIPE + "sweep:\n  list:\n    - {material.pressure: 0.0}\n"
                               "    - {material.pressure: 0.02}\n    - {material.pressure: 0.03}\n"))
    plan = make_plan(family, replicas=2, batch_seed=None, output=tmp_path, only=None, shard=None, environ={})
    assert [v.point for v in plan.variants] == [0, 1, 2, 0, 1, 2]
    assert plan.batch_seed == 3  # the recipe's seed by default
    assert [plan.recipe(v).material.pressure for v in plan.variants] == [0.0, 0.02, 0.03] * 2
    # variant 4 is the same in a batch of 2 replicas or 5
    bigger = make_plan(family, replicas=5, batch_seed=None, output=tmp_path, only=None, shard=None, environ={})
    assert bigger.variants[4] == plan.variants[4]


BAD_SWEEP = """\
sweep:
  grid:
    material.poisson: [0.3, 0.7]
    tools.3.spot.radius: [0.5]
    material.pressur: [1]
  list:
    - {material.thickness: 0}
  random:
    samples: 2
    fields:
      material.young: {uniform: [-1, -0.5]}
"""


def test_sweep_values_are_validated_like_overrides_with_line_numbers(tmp_path, capsys):
    recipe = write(tmp_path, RECIPE + BAD_SWEEP)
    n = RECIPE.count("\n")
    assert main(["batch", str(recipe), "--dry-run", "-o", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert f"{recipe}:{n + 3}:29: material.poisson: got the number 0.7 (expected < 0.5)" in err
    assert f"{recipe}:{n + 4}:5: tools.3.spot.radius: item 3 does not exist (tools has 1 item)" in err
    assert any(x.startswith(f"{recipe}:{n + 5}:") and "unknown key 'pressur' (did you mean 'pressure'?" in x for x in err)
    assert f"{recipe}:{n + 7}:28: material.thickness: got the integer 0 (expected > 0)" in err
    assert any(x.startswith(f"{recipe}:{n + 11}:23: material.young: got the number -") for x in err)
    # the same text as a --set override gives the same message (without a position)
    assert main(["validate", str(write(tmp_path)), "--set", "material.poisson=0.7"]) == 2
    assert "material.poisson: got the number 0.7 (expected < 0.5)" in capsys.readouterr().err


@pytest.mark.parametrize("sweep, where, message", [
    ("sweep:\n  grdi: {}\n", (2, 3), "unknown key 'grdi' (did you mean 'grid'?"),
    ("sweep:\n  grid:\n    seed: [1, 2]\n", (3, 5), "'seed' cannot be swept"),
    ("sweep:\n  grid:\n    mesh.edge: 0.3\n", (3, 16), "expected a non-empty list of values to try"),
    ("sweep:\n  grid:\n    mesh.edge: [0.3]\n  list:\n    - {mesh.edge: 0.3}\n", (5, 8),
     f"already swept by grid (line {RECIPE.count(chr(10)) + 3})"),
    ("sweep:\n  random:\n    fields: {mesh.edge: {uniform: [0.3, 0.4]}}\n", (2, 3), "missing required key 'samples'"),
    ("sweep:\n  random:\n    samples: 2\n    fields: {mesh.edge: {gauss: [0.3, 1]}}\n", (4, 25), "unknown distribution 'gauss'"),
    ("sweep:\n  random:\n    samples: 2\n    fields: {mesh.edge: {uniform: [0.4, 0.3]}}\n", (4, 25), "expected low < high"),
])
def test_sweep_structure_errors(tmp_path, capsys, sweep, where, message):
    recipe = write(tmp_path, RECIPE + sweep)
    n = RECIPE.count("\n")
    with pytest.raises(RecipeError) as e:
        load_family(recipe)
    (d,) = e.value.diagnostics
    assert (d.line - n, d.col) == where and message in d.message, str(d)
    assert main(["validate", str(recipe)]) == 2  # growcli validate checks the sweep too
    assert message in capsys.readouterr().err


# ------------------------------------------------------------------------------------------------
# Running: determinism across workers and executors


def test_reference_batch_layout_manifest_and_records(reference):
    _, root = reference
    for k in range(3):
        d = root / f"v{k:04d}"
        for name in ["manifest.json", "tiny.ply", "tiny.png", "checkpoint.npz", "frames/tiny.0002.ply"]:
            assert (d / name).is_file(), (d, name)
        m = json.loads((d / "manifest.json").read_text())
        assert io.validate_manifest(m) == [] and m["status"] == "done"
    plies = {(root / f"v{k:04d}" / "tiny.ply").read_bytes() for k in range(3)}
    assert len(plies) == 3  # the seeds differ, so do the shapes
    records = read_records(root / "batch.jsonl")
    assert sorted(records) == [0, 1, 2]
    for k, rec in records.items():
        assert rec["status"] == "done" and rec["attempts"] == 1 and rec["folder"] == f"v{k:04d}"
        assert verify_files(root / rec["folder"], rec["files"]) == ""
        assert set(rec["files"]) == {p.relative_to(root / rec["folder"]).as_posix()
                                     for p in (root / rec["folder"]).rglob("*") if p.is_file()}
    s = json.loads((root / "batch_summary.json").read_text())
    assert s["total"] == 3 and s["done"] == 3 and s["failed"] == [] and s["missing"] == []
    assert [v["seed"] for v in s["variants"]] == [records[k]["seed"] for k in range(3)]


def test_a_variant_alone_equals_it_in_the_batch(reference, tmp_path):
    recipe, root = reference
    assert batch(recipe, tmp_path / "alone", "--variants", "3", "--only", "2") == 0
    alone = tmp_path / "alone" / "tiny"
    assert sorted(p.name for p in alone.iterdir() if p.is_dir()) == ["v0002"]
    assert snapshot(alone / "v0002") == snapshot(root / "v0002")
    # and in a batch of 5 (its seed depends on its number only)
    assert batch(recipe, tmp_path / "five", "--variants", "5", "--only", "2,4") == 0
    assert snapshot(tmp_path / "five" / "tiny" / "v0002") == snapshot(root / "v0002")
    # the recorded command grows it with growcli run, byte for byte
    cmd = read_records(root / "batch.jsonl")[2]["command"]
    assert cmd[:3] == ["growcli", "run", str(recipe)]
    assert main([*cmd[1:], "-o", str(tmp_path / "run"), "--quiet"]) == 0
    assert (tmp_path / "run" / "tiny" / "tiny.ply").read_bytes() == (root / "v0002" / "tiny.ply").read_bytes()


def test_two_workers_give_the_same_bytes_as_one(reference, tmp_path):
    recipe, root = reference
    assert batch(recipe, tmp_path / "o", "--variants", "3", "--workers", "2") == 0
    assert snapshot(tmp_path / "o" / "tiny") == snapshot(root)


def test_dask_local_cluster_gives_the_same_files_and_retries_a_killed_worker(reference, tmp_path, monkeypatch):
    import distributed  # noqa: F401  (a test requirement, pyproject [test]: an error if missing, not a skip)
    recipe, root = reference
    monkeypatch.setenv("GROWCLI_TEST_KILL", f"1:1:{tmp_path}")  # variant 1's worker dies once, mid-run
    assert hooked(str(recipe), "-o", str(tmp_path / "d"), "--quiet", "--variants", "3", "--workers", "2",
                  "--scheduler", "dask-local") == 0
    assert snapshot(tmp_path / "d" / "tiny") == snapshot(root)
    assert read_records(tmp_path / "d" / "tiny" / "batch.jsonl")[1]["resumed"] is True


def test_an_existing_dask_scheduler_by_address(reference, tmp_path):
    import distributed
    recipe, root = reference
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        address = cluster.scheduler_address
        assert address.startswith("tcp://127.0.0.1:")
        code = batch(recipe, tmp_path / "a", "--variants", "3", "--only", "1", "--scheduler", "dask://" + address[6:])
    assert code == 0
    assert snapshot(tmp_path / "a" / "tiny" / "v0001") == snapshot(root / "v0001")


# ------------------------------------------------------------------------------------------------
# Failures, kills and resume


def test_a_finished_run_without_its_record_is_adopted_not_rerun(reference, tmp_path, capsys):
    import shutil

    recipe, root = reference
    shutil.copytree(root.parent, tmp_path / "a")
    out = tmp_path / "a" / "tiny"
    lines = (out / "batch.jsonl").read_text().splitlines()
    keep = [x for x in lines if json.loads(x)["index"] != 2]
    (out / "batch.jsonl").write_text("\n".join(keep) + '\n{"index": 2, "torn li')  # as if killed mid-append
    before = snapshot(out / "v0002")
    mtime = (out / "v0002" / "tiny.ply").stat().st_mtime_ns
    assert main(["batch", str(recipe), "-o", str(tmp_path / "a"), "--variants", "3"]) == 0
    assert "to run" not in capsys.readouterr().err  # nothing ran
    rec = read_records(out / "batch.jsonl")[2]
    assert rec["adopted"] is True and rec["status"] == "done" and verify_files(out / "v0002", rec["files"]) == ""
    assert snapshot(out / "v0002") == before and (out / "v0002" / "tiny.ply").stat().st_mtime_ns == mtime
    assert all(json.loads(x) for x in (out / "batch.jsonl").read_text().splitlines()[len(keep) + 1:])


def test_killed_worker_is_retried_once_and_resumes(reference, tmp_path, monkeypatch):
    recipe, root = reference
    monkeypatch.setenv("GROWCLI_TEST_KILL", f"1:1:{tmp_path}")
    assert hooked(str(recipe), "-o", str(tmp_path / "k"), "--quiet", "--variants", "3", "--workers", "2") == 0
    out = tmp_path / "k" / "tiny"
    rec = read_records(out / "batch.jsonl")[1]
    assert rec["attempts"] == 2 and rec["resumed"] is True and rec["status"] == "done"
    assert snapshot(out) == snapshot(root)


def test_a_full_disk_in_one_variant_fails_that_variant_with_the_reason_and_leaves_no_temp_file(reference, tmp_path, monkeypatch, capsys):
    """docs/batch.md: a variant's own system fault is that variant's failure (exit 3, reason named);
    the batch's own files and the other variants are written, and a rerun with room completes it."""
    from growcli.output import atomic

    recipe, root = reference
    monkeypatch.setenv("GROWCLI_TEST_ENOSPC", "1")
    out = tmp_path / "full"
    assert hooked(str(recipe), "-o", str(out), "--variants", "3", "--workers", "1") == 3
    err = capsys.readouterr().err
    assert "v0001 failed: " in err and "the disk is full (ENOSPC)" in err and "Traceback" not in err, err
    rec = read_records(out / "tiny" / "batch.jsonl")
    assert [rec[k]["status"] for k in range(3)] == ["done", "failed", "done"]
    assert "the disk is full (ENOSPC)" in rec[1]["reason"]
    assert [p for p in out.rglob(".*") if atomic.is_temp(p)] == []
    monkeypatch.delenv("GROWCLI_TEST_ENOSPC")
    assert hooked(str(recipe), "-o", str(out), "--quiet", "--variants", "3", "--workers", "1") == 0
    assert snapshot(out / "tiny") == snapshot(root)


def test_worker_killed_twice_fails_the_variant_then_a_rerun_completes_it(reference, tmp_path, monkeypatch, capsys):
    recipe, root = reference
    out = tmp_path / "k" / "tiny"
    monkeypatch.setenv("GROWCLI_TEST_KILL", f"1:2:{tmp_path}")
    assert hooked(str(recipe), "-o", str(tmp_path / "k"), "--variants", "3") == 3
    err = capsys.readouterr().err
    assert "v0001 failed: worker process died (exit code -9) on each of 2 attempts" in err
    s = json.loads((out / "batch_summary.json").read_text())
    assert s["done"] == 2 and [f["folder"] for f in s["failed"]] == ["v0001"]
    assert "worker process died" in s["failed"][0]["reason"]
    finished = {k: (out / f"v000{k}" / "tiny.ply").stat().st_mtime_ns for k in (0, 2)}
    monkeypatch.delenv("GROWCLI_TEST_KILL")
    assert main(["batch", str(recipe), "-o", str(tmp_path / "k"), "--variants", "3"]) == 0
    err = capsys.readouterr().err
    assert "v0000 already done (verified), skipped" in err and "v0002 already done (verified), skipped" in err
    assert {k: (out / f"v000{k}" / "tiny.ply").stat().st_mtime_ns for k in (0, 2)} == finished  # untouched
    assert snapshot(out) == snapshot(root)


def test_killing_the_whole_batch_then_rerunning_gives_the_uninterrupted_files(reference, tmp_path):
    recipe, root = reference
    out = tmp_path / "x"
    env = {**os.environ, "GROWCLI_TEST_SLOW": "0.8",
           "PYTHONPATH": os.pathsep.join([str(Path(__file__).parent), os.environ.get("PYTHONPATH", "")])}
    child = "import sys\nfrom test_batch import hooked\nsys.exit(hooked(*sys.argv[1:]))\n"
    cmd = [sys.executable, "-c", child, str(recipe), "-o", str(out), "--variants", "3", "--quiet"]
    proc = subprocess.Popen(cmd, env=env, start_new_session=True)
    try:
        deadline = time.monotonic() + 60
        while not (out / "tiny" / "v0001" / "checkpoint.npz").exists():
            assert proc.poll() is None and time.monotonic() < deadline
            time.sleep(0.01)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the batch and its worker, mid-way through variant 1
        proc.wait()
    part = out / "tiny"
    assert not (part / "batch_summary.json").exists() and not (part / "v0001" / "tiny.ply").exists()
    assert json.loads((part / "v0001" / "manifest.json").read_text())["status"] == "running"
    assert batch(recipe, out, "--variants", "3") == 0
    assert snapshot(part) == snapshot(root)
    recs = read_records(part / "batch.jsonl")
    assert recs[1]["resumed"] is True and recs[2]["resumed"] is False


def test_failed_variants_exit_3_with_reasons_and_others_finish(tmp_path, capsys):
    recipe = write(tmp_path, RECIPE + "sweep:\n  list:\n    - {limits.max_vertices: 100}\n    - {limits.max_vertices: 100000}\n")
    assert main(["batch", str(recipe), "-o", str(tmp_path / "f"), "--variants", "1"]) == 3
    err = capsys.readouterr().err
    assert "v0000 failed: vertex budget exceeded" in err
    root = tmp_path / "f" / "tiny"
    s = json.loads((root / "batch_summary.json").read_text())
    assert s["done"] == 1 and s["failed"][0]["index"] == 0 and "vertex budget" in s["failed"][0]["reason"]
    assert json.loads((root / "v0001" / "manifest.json").read_text())["status"] == "done"
    assert (root / "contact_sheet.png").is_file()


def test_a_changed_file_is_detected_and_redone(reference, tmp_path, capsys):
    recipe, root = reference
    import shutil

    copy = tmp_path / "c"
    shutil.copytree(root.parent, copy)
    ply = copy / "tiny" / "v0001" / "tiny.ply"
    good = ply.read_bytes()
    ply.write_bytes(good[:-8] + b"corrupt!")
    assert main(["batch", str(recipe), "-o", str(copy), "--variants", "3"]) == 0
    err = capsys.readouterr().err
    assert "v0001: tiny.ply does not match its recorded SHA-256" in err and "v0000 already done" in err
    assert ply.read_bytes() == good
    assert (copy / "tiny" / "v0001.previous" / "tiny.ply").read_bytes().endswith(b"corrupt!")  # kept, not lost


# ------------------------------------------------------------------------------------------------
# Contact sheet


def test_contact_sheet_tiles_the_previews_with_labels(reference, tmp_path):
    import OpenImageIO as oiio

    recipe, root = reference
    sheet = oiio.ImageBuf(str(root / "contact_sheet.png")).get_pixels(oiio.UINT8)
    tile, pad, label = 128, 4, 28
    assert sheet.shape == (2 * (tile + label + 2 * pad), 2 * (tile + 2 * pad), 3)  # 3 variants: 2 x 2
    tiles = [sheet[pad:pad + tile, pad:pad + tile], sheet[pad:pad + tile, tile + 3 * pad:2 * tile + 3 * pad]]
    for k, t in enumerate(tiles):  # each variant's own preview, scaled to the tile
        src = oiio.ImageBuf(str(root / f"v000{k}" / "tiny.png"))
        want = oiio.ImageBufAlgo.resize(src, roi=oiio.ROI(0, tile, 0, tile, 0, 1, 0, 4)).get_pixels(oiio.UINT8)
        want = np.rint(want[..., :3] * (want[..., 3:4] / 255.0)).astype(np.uint8)
        assert np.array_equal(t, want) and t.std() > 5  # a picture, not a blank
    labels = [sheet[pad + tile:pad + tile + label, pad:pad + tile], sheet[pad + tile:pad + tile + label, tile + 3 * pad:]]
    assert all((lab > 128).sum() > 50 for lab in labels) and not np.array_equal(labels[0], labels[1])
    empty = sheet[tile + label + 3 * pad:, tile + 3 * pad:]  # no fourth variant
    assert empty.max() <= 60
    # without a font, digits are drawn; the pictures are the same
    plan = make_plan(load_family(recipe), replicas=3, batch_seed=None, output=root.parent, only=None, shard=None,
                        environ={})
    contact_sheet(plan, tmp_path / "digits.png", use_font=False)
    digits = oiio.ImageBuf(str(tmp_path / "digits.png")).get_pixels(oiio.UINT8)
    assert np.array_equal(digits[pad:pad + tile, pad:pad + tile], tiles[0])
    lab = digits[pad + tile:pad + tile + label, pad:pad + tile]
    assert (lab == 255).sum() > 20 and not np.array_equal(lab, labels[0])


# ------------------------------------------------------------------------------------------------
# USD (optional extra growcli[usd])


def test_usd_export_of_a_batch_is_a_variant_set_of_time_sampled_meshes(reference, tmp_path):
    import shutil

    from pxr import Usd, UsdGeom

    recipe, root = reference
    shutil.copytree(root.parent, tmp_path / "u")
    out = tmp_path / "u" / "tiny"
    assert batch(recipe, tmp_path / "u", "--variants", "3", "--usd") == 0  # nothing reruns; the stage is written
    assert snapshot(out / "v0001") == snapshot(root / "v0001")
    stage = Usd.Stage.Open(str(out / "tiny.usda"))
    assert stage is not None and list(stage.GetCompositionErrors()) == []
    assert UsdGeom.GetStageUpAxis(stage) == UsdGeom.Tokens.z
    vset = stage.GetDefaultPrim().GetVariantSets().GetVariantSet("variant")
    assert vset.GetVariantNames() == ["v0000", "v0001", "v0002"]
    records = read_records(out / "batch.jsonl")
    for k in (0, 2):
        vset.SetVariantSelection(f"v000{k}")
        mesh = UsdGeom.Mesh(stage.GetPrimAtPath("/tiny/mesh"))
        assert mesh and mesh.GetPrim().GetCustomDataByKey("growcli:seed") == records[k]["seed"]
        assert mesh.GetPointsAttr().GetTimeSamples() == [1.0, 2.0]
        for frame in (1, 2):  # per-frame topology and points, as in the frame files
            V, F, _ = meshfile.read_mesh(out / f"v000{k}" / "frames" / f"tiny.000{frame}.ply")
            assert np.array_equal(np.asarray(mesh.GetPointsAttr().Get(frame)), V.astype(np.float32))
            assert np.array_equal(np.asarray(mesh.GetFaceVertexIndicesAttr().Get(frame)), F.ravel())
            assert np.asarray(mesh.GetFaceVertexCountsAttr().Get(frame)).tolist() == [3] * len(F)
        assert mesh.GetPrim().GetAttribute("growcli:time").Get(2) == pytest.approx(0.4)


def test_shards_finishing_together_leave_a_summary_of_every_shards_variants(tmp_path, monkeypatch):
    """Shard 0/2 finishes while shard 1/2 is running: the summary 1/2 writes last must count both."""
    recipe = write(tmp_path)
    out = tmp_path / "s"
    real = workers.run_local
    others = []

    def meanwhile_the_other_shard_finishes(*a, **k):
        monkeypatch.setattr(command, "run_local", real)  # the other shard runs its own variants plainly
        others.append(batch(recipe, out, "--variants", "4", "--shard", "0/2", "--no-contact-sheet"))
        return real(*a, **k)

    monkeypatch.setattr(command, "run_local", meanwhile_the_other_shard_finishes)
    assert batch(recipe, out, "--variants", "4", "--shard", "1/2", "--no-contact-sheet") == 0 and others == [0]
    s = json.loads((out / "tiny" / "batch_summary.json").read_text())
    assert s["done"] == 4 and not s["missing"] and len(read_records(out / "tiny" / "batch.jsonl")) == 4


def test_a_plan_over_max_variants_is_refused_before_any_variant_is_made(tmp_path, capsys, monkeypatch):
    from growcli import recipe as rc

    recipe = write(tmp_path)
    calls = []
    real = rc.RecipeFamily.variant
    monkeypatch.setattr(rc.RecipeFamily, "variant", lambda self, p, s: calls.append(p) or real(self, p, s))
    assert main(["batch", str(recipe), "-o", str(tmp_path / "o"), "--variants", "100000000000", "--dry-run"]) == 2
    err = capsys.readouterr().err
    assert "100,000,000,000 variants, over --max-variants 100,000" in err
    assert calls == [] and not (tmp_path / "o").exists()  # refused from the plan's size: no variant was made


def test_a_long_dry_run_validates_each_sweep_point_once(tmp_path, capsys, monkeypatch):
    from growcli import recipe as rc

    recipe = write(tmp_path, RECIPE + "sweep:\n  list:\n    - {material.thickness: 0.03}\n    - {material.thickness: 0.04}\n")
    calls = []
    real = rc.RecipeFamily.variant
    monkeypatch.setattr(rc.RecipeFamily, "variant", lambda self, p, s: calls.append(p) or real(self, p, s))
    assert main(["batch", str(recipe), "-o", str(tmp_path / "o"), "--variants", "500", "--dry-run"]) == 0
    lines = [x for x in capsys.readouterr().out.splitlines() if x.startswith("  v")]
    assert len(lines) == 1000 and "material.thickness=0.04" in lines[1] and "(base parameters)" in lines[2]
    assert sorted(calls) == [0, 0, 1, 1]  # validated up front, then described, once per point
