"""The Dask executor on a LocalCluster: the same trials as local processes, a killed
worker's batch rerun, a worker without a plugin named clearly (not a hang)."""

from __future__ import annotations

import json
import os
import signal
from pathlib import Path
from typing import Any

import pytest

distributed = pytest.importorskip("distributed")

from bayesarb.cli import main  # noqa: E402 - after the skip
from bayesarb.errors import InputError  # noqa: E402
from bayesarb.executors import DaskExecutor, LocalExecutor  # noqa: E402
from bayesarb.sweep import load_sweep  # noqa: E402

from test_sweep import SMALL, keyed, read_lines, write_sweep  # noqa: E402


@pytest.fixture(scope="module")
def cluster() -> Any:
    import logging

    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                  silence_logs=logging.ERROR) as c:
        yield c


def test_dask_gives_the_local_results(tmp_path: Path, cluster: Any, capsys: pytest.CaptureFixture[str]) -> None:
    sweep = write_sweep(tmp_path, SMALL)
    local, remote = tmp_path / "local", tmp_path / "dask"
    assert main(["sweep", str(sweep), "--out", str(local), "--jobs", "1", "--no-progress"]) == 0
    assert main(["sweep", str(sweep), "--out", str(remote), "--executor", "dask",
                 "--scheduler", cluster.scheduler_address, "--no-progress"]) == 0
    assert "on 2 worker(s)" in capsys.readouterr().err
    assert keyed(read_lines(local)) == keyed(read_lines(remote)) and len(read_lines(remote)) == 24
    a = json.loads((local / "summary.json").read_text())
    b = json.loads((remote / "summary.json").read_text())
    assert a["points"] == b["points"]


def test_compare_on_dask(tmp_path: Path, cluster: Any, capsys: pytest.CaptureFixture[str]) -> None:
    scenario = str(Path(__file__).resolve().parent.parent / "scenarios" / "head_on.yaml")
    assert main(["compare", scenario, "--trials", "4", "--json", "--jobs", "1", "--no-progress"]) == 0
    local = json.loads(capsys.readouterr().out)
    assert main(["compare", scenario, "--trials", "4", "--json", "--executor", "dask",
                 "--scheduler", cluster.scheduler_address, "--no-progress"]) == 0
    assert json.loads(capsys.readouterr().out) == local


def test_a_killed_dask_worker_loses_no_trial(tmp_path: Path, cluster: Any) -> None:
    plan = load_sweep(write_sweep(tmp_path, SMALL))
    client = distributed.Client(cluster)
    try:
        pids = client.run(os.getpid)
    finally:
        client.close()
    victim = sorted(pids.values())[0]
    executor = DaskExecutor(scheduler=cluster.scheduler_address, task_trials=2)
    outcomes: list[Any] = []

    def on_result(o: Any) -> None:
        outcomes.append(o)
        if len(outcomes) == 4:
            os.kill(victim, signal.SIGKILL)  # mid-sweep: the nanny restarts it, Dask reruns its batch

    with executor:
        executor.run(plan.job(), plan.trials(), on_result)
    keys = [o.trial.key for o in outcomes]
    assert len(keys) == len(set(keys)) == plan.total
    local: list[Any] = []
    LocalExecutor(1).run(plan.job(), plan.trials(), local.append)
    assert {o.trial.key: o.summary for o in outcomes} == {o.trial.key: o.summary for o in local}
    cluster.wait_for_workers(2, timeout=30)


def test_a_worker_without_the_plugin_is_a_clear_error(tmp_path: Path) -> None:
    import logging

    # workers that load only the kinematic world, not the khepera kit the scenario's perception needs
    env = {"BAYESARB_PLUGINS": "kinematic,maes,exact,arms"}
    plan = load_sweep(write_sweep(tmp_path, SMALL))
    executor = DaskExecutor(workers=1, cluster_options={"env": env, "silence_logs": logging.ERROR})
    with executor, pytest.raises(InputError) as info:
        executor.run(plan.job(), plan.trials(), lambda o: None)
    message = str(info.value)
    assert "Dask worker tcp://" in message and "khepera" in message and "plugins the scenario names" in message


def test_killed_worker_then_killed_client_then_resume_on_dask(tmp_path: Path) -> None:
    """The issue's scenario end to end: `sweep --executor dask` loses a worker process
    mid-sweep (the sweep goes on), then the client itself is killed; `--resume` on Dask
    finishes it with every trial exactly once."""
    import psutil

    from test_sweep import BIGGER, _spawn_sweep, _wait_for_lines

    sweep = write_sweep(tmp_path, BIGGER)
    out = tmp_path / "out"
    proc = _spawn_sweep([str(sweep), "--out", str(out), "--executor", "dask", "--jobs", "2"])
    try:
        _wait_for_lines(out / "trials.jsonl", 6, proc)
        workers = [c for c in psutil.Process(proc.pid).children(recursive=True)
                   if "spawn_main" in " ".join(c.cmdline())]
        assert workers, "no Dask worker process found"
        workers[0].kill()
        _wait_for_lines(out / "trials.jsonl", 30, proc)  # the sweep went on without it
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the client and its cluster, as a crash would
        proc.communicate(timeout=30)
    assert (out / "INCOMPLETE").exists() and not (out / "summary.json").exists()
    resumed = _spawn_sweep([str(sweep), "--out", str(out), "--resume", "--executor", "dask", "--jobs", "2"])
    _, err = resumed.communicate(timeout=180)
    assert resumed.returncode == 0, err
    rows = read_lines(out)
    assert len(rows) == 96 and len(keyed(rows)) == 96
    plan = load_sweep(sweep)
    assert {(r["point"], r["arm"], r["index"], r["seed"]) for r in rows} == {
        (t.point, t.arm, t.index, t.seed) for t in plan.trials()}
