"""An interrupted ``compare``: every finished trial kept, exit 130, and a folder that
holds an earlier finished comparison is marked incomplete with the old summary gone."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from bayesarb.cli import main
from interrupt import default_ctrl_c

REPO = Path(__file__).resolve().parent.parent
HEAD_ON = REPO / "scenarios" / "head_on.yaml"


def test_ctrl_c_keeps_finished_trials_and_no_old_summary(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "res"
    # an earlier, finished comparison in the folder
    assert main(["compare", str(HEAD_ON), "--trials", "2", "--jobs", "1", "--no-progress", "--out", str(out)]) == 0
    assert (out / "summary.json").exists() and not (out / "INCOMPLETE").exists()
    capsys.readouterr()

    proc = subprocess.Popen([sys.executable, "-m", "bayesarb", "compare", str(HEAD_ON), "--trials", "2000",
                             "--jobs", "2", "--no-progress", "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
                            preexec_fn=default_ctrl_c)
    partial = out / "trials.partial.jsonl"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and proc.poll() is None:
        if partial.exists() and partial.read_text().count("\n") >= 20:
            break
        time.sleep(0.05)
    assert proc.poll() is None, proc.communicate()
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 130, err
    assert "the folder is marked incomplete" in err
    # the old comparison's files are gone; the folder says it is incomplete
    assert (out / "INCOMPLETE").exists()
    assert not (out / "summary.json").exists() and not (out / "trials.jsonl").exists()
    assert not (out / "traces").exists()
    rows = [json.loads(line) for line in partial.read_text().splitlines()]  # whole lines only
    assert len(rows) >= 20
    assert len({(r["arm"], r["index"]) for r in rows}) == len(rows)
    # plot refuses it
    assert main(["plot", str(out)]) == 2
    assert "incomplete" in capsys.readouterr().err
