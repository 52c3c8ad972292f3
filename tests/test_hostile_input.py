"""Hostile input that needs a setup the corpus files cannot hold: special files, output
locations, results folders, limits raised through the environment, and the real
command's time and memory on the worst cases.

Every case goes through the command line and must exit 2 with the file (or option),
the key path and the culprit, before any work starts and without a traceback.
"""

from __future__ import annotations

import json
import os
import re
import stat
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from bayesarb import cli
from bayesarb.fileio import INCOMPLETE_MARKER, _expanded_size, _Loader, mark_incomplete, parse_yaml
from bayesarb.limits import LIMITS

CORPUS = Path(__file__).parent / "bad_input"
OK = CORPUS / "ok"
ROOT = Path(__file__).parent.parent


def _cli(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str]:
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    message = out + err
    assert "Traceback" not in message and "internal error" not in message, message
    return code, message


# -- input files that are not regular files, or too large ------------------------------------


def test_a_fifo_is_refused_without_blocking(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    fifo = tmp_path / "scenario.yaml"
    os.mkfifo(fifo)  # nobody writes to it: opening it for reading would block forever
    code, message = _cli(capsys, "validate", str(fifo))
    assert code == 2 and str(fifo) in message and "FIFO" in message and "not a regular file" in message


@pytest.mark.skipif(not Path("/dev/zero").exists(), reason="no /dev/zero")
def test_dev_zero_is_refused_without_reading(capsys: pytest.CaptureFixture[str]) -> None:
    code, message = _cli(capsys, "validate", "/dev/zero")
    assert code == 2 and "/dev/zero" in message and "character device" in message


def test_a_file_over_the_size_limit_names_the_limit_and_its_variable(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    big = tmp_path / "big.yaml"
    big.write_text("# padding\n" * 300)  # 3,000 bytes
    monkeypatch.setenv("BAYESARB_MAX_FILE_BYTES", "2000")
    code, message = _cli(capsys, "validate", str(big))
    assert code == 2 and "big.yaml" in message and "3,000" in message and "2,000" in message
    assert "BAYESARB_MAX_FILE_BYTES" in message
    monkeypatch.setenv("BAYESARB_MAX_FILE_BYTES", "4000")  # raised: the file is read (and is empty YAML)
    code, message = _cli(capsys, "validate", str(big))
    assert code == 2 and "empty" in message


def test_a_very_long_value_is_cut_in_the_middle_of_its_message(tmp_path: Path,
                                                               capsys: pytest.CaptureFixture[str]) -> None:
    # the message quoted all 200,000 characters of the value: one line, but hundreds of screens
    path = OK / "long_world.yaml"  # beside the networks it refers to
    try:
        path.write_text((OK / "scenario.yaml").read_text().replace("world: kinematic", "world: " + "k" * 200_000))
        code, message = _cli(capsys, "run", str(path))
    finally:
        path.unlink(missing_ok=True)
    assert code == 2 and len(message) < 2500 and f"{path}: world: unknown world 'kkk" in message
    assert "characters left out" in message and "known: kinematic" in message[-200:]


def test_a_limit_variable_that_is_not_a_number_is_bad_input(
        capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("BAYESARB_MAX_TICKS", "lots")
    code, message = _cli(capsys, "validate", str(OK / "scenario.yaml"))
    assert code == 2 and "BAYESARB_MAX_TICKS" in message and "'lots'" in message


@pytest.mark.parametrize("variable", ["BAYESARB_MAX_JOBS", "BAYESARB_MAX_FILE_BYTES"])
def test_a_bad_limit_variable_is_bad_input_even_where_its_limit_is_not_reached(
        variable: str, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    # validate never asks for --jobs: the variable used to be read only when a limit was
    # checked, so a typo in it passed unnoticed until some later command needed it
    monkeypatch.setenv(variable, "abc")
    code, message = _cli(capsys, "validate", str(OK / "scenario.yaml"))
    assert code == 2 and f"{variable}: must be a positive integer" in message and "'abc'" in message
    monkeypatch.setenv(variable, "100000000")  # a good value: the command runs
    assert _cli(capsys, "validate", str(OK / "scenario.yaml"))[0] == 0


@pytest.mark.parametrize("value, code", [("99999999999999999999999999", 2), ("1000000000000000000", 0)])
def test_a_limit_variable_is_bounded_and_a_raised_limit_allocates_nothing(
        value: str, code: int, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    # 26 digits ended in an OverflowError (the bound as a read size), 10**18 in a MemoryError
    monkeypatch.setenv("BAYESARB_MAX_FILE_BYTES", value)
    got, message = _cli(capsys, "validate", str(OK / "scenario.yaml"))
    assert got == code, message
    if code:
        assert "BAYESARB_MAX_FILE_BYTES: must be a positive integer of at most 1,000,000,000,000,000,000" in message


@pytest.mark.parametrize("value, shows", [("0", False), ("false", False), ("", False), ("1", True), ("yes", True)])
def test_bayesarb_debug_is_a_switch(value: str, shows: bool, capsys: pytest.CaptureFixture[str],
                                    monkeypatch: pytest.MonkeyPatch) -> None:
    # any value, 0 and false included, used to turn the traceback on
    from bayesarb.commands import plugins

    def boom(args: object) -> int:
        raise RuntimeError("a bug")

    monkeypatch.setattr(plugins, "run", boom)
    monkeypatch.setenv("BAYESARB_DEBUG", value)
    if shows:
        with pytest.raises(RuntimeError, match="a bug"):
            cli.main(["plugins"])
    else:
        assert cli.main(["plugins"]) == 1 and "internal error: RuntimeError: a bug" in capsys.readouterr().err


def test_an_evidence_sequence_over_the_row_limit_is_refused_before_any_row_is_read(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    rows = tmp_path / "rows.yaml"
    rows.write_text("- {}\n" * 4)
    monkeypatch.setenv("BAYESARB_MAX_SEQUENCE_ROWS", "3")
    code, message = _cli(capsys, "infer", str(OK / "bayes.yaml"), "--sequence", str(rows))
    assert code == 2 and str(rows) in message and "the number of rows is 4" in message
    assert "evidence sequence rows" in message and "BAYESARB_MAX_SEQUENCE_ROWS" in message
    monkeypatch.setenv("BAYESARB_MAX_SEQUENCE_ROWS", "4")
    code, message = _cli(capsys, "infer", str(OK / "bayes.yaml"), "--sequence", str(rows))
    assert code == 0


@pytest.mark.parametrize("engine", ["exact", "pomegranate"])
def test_nested_soft_evidence_in_a_sequence_names_the_file_and_row(engine: str, tmp_path: Path,
                                                                   capsys: pytest.CaptureFixture[str]) -> None:
    # [[0.2, 0.8]] passed the row check and was refused by the engine without file or row
    rows = tmp_path / "rows.yaml"
    rows.write_text("- side: left\n- side: [[0.2, 0.8]]\n")
    code, message = _cli(capsys, "infer", str(OK / "bayes.yaml"), "--sequence", str(rows), "--engine", engine)
    assert code == 2 and f"{rows}: [1].side: soft evidence on 'side' must be one list of 2 numbers" in message


def test_raising_the_ticks_limit_admits_a_long_episode(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    text = (OK / "scenario.yaml").read_text().replace("time_limit: 5", "time_limit: 20000")
    path = OK.parent / "ok" / "long.yaml"  # beside the networks it refers to
    try:
        path.write_text(text)
        code, message = _cli(capsys, "validate", str(path))
        assert code == 2 and "200,000" in message and "100,000" in message and "BAYESARB_MAX_TICKS" in message
        monkeypatch.setenv("BAYESARB_MAX_TICKS", "300000")
        code, message = _cli(capsys, "validate", str(path))
        assert code == 0, message
    finally:
        path.unlink(missing_ok=True)


# -- output locations, checked before any work -------------------------------------------


@pytest.fixture()
def no_work(monkeypatch: pytest.MonkeyPatch) -> list[str]:
    """Record any episode or trial run: a bad output location must stop the command first."""
    calls: list[str] = []
    from bayesarb.commands import compare, run

    def episode(*args: object, **kw: object) -> None:
        calls.append("episode")
        raise AssertionError("the episode ran before the output location was checked")

    def trials(*args: object, **kw: object) -> None:
        calls.append("trials")
        raise AssertionError("the trials ran before the output location was checked")

    monkeypatch.setattr(run, "run_episode", episode)
    monkeypatch.setattr(compare, "run_trials", trials)
    return calls


def _out_cases(tmp_path: Path) -> dict[str, tuple[Path, str]]:
    taken = tmp_path / "taken"
    taken.write_text("a file\n")
    return {"onto a file": (taken, "a file of that name exists"),
            "under a file": (taken / "results", "is a file, not a directory")}


@pytest.mark.parametrize("argv, option", [
    (["run", str(OK / "scenario.yaml"), "--out", "{}"], "--out"),
    (["compare", str(OK / "scenario.yaml"), "--out", "res/{}/x"], "--out"),
    (["sweep", "s.yaml", "--out", "{}"], "--out"),
    (["draw", str(OK / "bn.yaml"), "--out", "{}.dot"], "--out"),
    (["learn", str(OK / "bayes.yaml"), "t", "--out", "{}.yaml"], "--out"),
    (["replay", "{}", "--out", "p.html"], "RESULTS_DIR_OR_TRACE"),
    (["plot", "{}"], "RESULTS_DIR"),
    (["validate", "{}.yaml"], "FILE"),
], ids=lambda v: v[0] if isinstance(v, list) else None)
def test_a_name_too_long_for_the_file_system_is_refused_by_the_parser(
        argv: list[str], option: str, capsys: pytest.CaptureFixture[str]) -> None:
    # each ended in an internal error (OSError: File name too long) from the first exists()
    long = "a" * 300
    code, message = _cli(capsys, *(a.format(long) for a in argv))
    assert code == 2 and f"argument {option}: the name 'aaaa" in message and "above the file system's" in message


@pytest.mark.parametrize("bad, needle", [("a" * 300 + ".yaml", "the name 'aaaa"),
                                         ('"bn\\0.yaml"', "the path holds a NUL character")], ids=["long", "nul"])
@pytest.mark.parametrize("kind", ["scenario network", "extends", "sweep scenario"])
def test_a_path_no_file_can_have_inside_a_file_is_refused_at_its_key(kind: str, bad: str, needle: str,
                                                                    tmp_path: Path,
                                                                    capsys: pytest.CaptureFixture[str]) -> None:
    # the first is_dir()/is_file() on a long name raised OSError, os.stat on a NUL a ValueError:
    # internal errors (a NUL in a scenario's network was "not found: bn .yaml")
    long = bad
    path = tmp_path / "f.yaml"
    if kind == "scenario network":
        path.write_text((OK / "scenario.yaml").read_text().replace("behavior_network: bn.yaml",
                                                                   f"behavior_network: {long}"))
        argv, key = ["validate", str(path)], "controller.behavior_network"
    elif kind == "extends":
        path.write_text(f"extends: {long}\n")
        argv, key = ["infer", str(path)], "extends"
    else:
        path.write_text(f"scenario: {long}\ntrials: 1\ngrid: {{noise: [0.1]}}\n")
        argv, key = ["sweep", str(path), "--dry-run"], "scenario"
    code, message = _cli(capsys, *argv)
    assert code == 2 and f"{path}: {key}: {needle}" in message


@pytest.mark.parametrize("kind", ["scenario network", "extends", "sweep scenario"])
def test_a_symbolic_link_loop_inside_a_file_is_refused_at_its_key(kind: str, tmp_path: Path,
                                                                 capsys: pytest.CaptureFixture[str]) -> None:
    # extends: ended in an internal error (RuntimeError: Symlink loop), a scenario's network
    # and a sweep's scenario were 'not found'
    os.symlink("loop.yaml", tmp_path / "loop.yaml")
    path = tmp_path / "f.yaml"
    if kind == "scenario network":
        path.write_text((OK / "scenario.yaml").read_text().replace("behavior_network: bn.yaml",
                                                                   "behavior_network: loop.yaml"))
        argv, key, what = ["validate", str(path)], "controller.behavior_network", "referenced file"
    elif kind == "extends":
        path.write_text("extends: loop.yaml\n")
        argv, key, what = ["infer", str(path)], "extends", "the extended file"
    else:
        path.write_text("scenario: loop.yaml\ntrials: 1\ngrid: {noise: [0.1]}\n")
        argv, key, what = ["sweep", str(path), "--dry-run"], "scenario", "scenario file"
    code, message = _cli(capsys, *argv)
    assert code == 2 and f"{path}: {key}: {what} is a symbolic link loop: " in message, message


@pytest.mark.parametrize("argv", [["run", str(OK / "scenario.yaml"), "--out"],
                                  ["compare", str(OK / "scenario.yaml"), "--trials", "1", "--out"],
                                  ["sweep", str(ROOT / "scenarios" / "sweeps" / "head_on_speed_noise.yaml"), "--out"],
                                  ["learn", str(OK / "bayes.yaml"), "x", "--out"], ["replay", "x", "--out"],
                                  ["replay", "x", "--gif"]],
                         ids=["run", "compare", "sweep", "learn", "replay-out", "replay-gif"])
def test_an_out_that_is_a_symbolic_link_loop_is_refused(argv: list[str], tmp_path: Path, no_work: list[str],
                                                        capsys: pytest.CaptureFixture[str]) -> None:
    # learn and replay ended in an internal error (RuntimeError: Symlink loop), run and
    # compare in 'cannot write results: File exists' after the episodes had run
    out = tmp_path / ("loop.gif" if argv[-1] == "--gif" else "loop.yaml")
    os.symlink(out.name, out)
    code, message = _cli(capsys, *argv, str(out))
    assert code == 2 and f"{out}: {argv[-1]}: is a symbolic link loop (it leads back to itself)" in message, message
    assert no_work == [] and out.is_symlink()


def test_new_plugin_refuses_a_name_too_long_for_a_folder(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, message = _cli(capsys, "new-plugin", "a" * 300, "--kind", "engine")
    assert code == 2 and "NAME: the name must be at most 64" in message


@pytest.mark.parametrize("command", ["run", "compare"])
@pytest.mark.parametrize("where", ["onto a file", "under a file"])
def test_out_is_checked_before_the_run(command: str, where: str, tmp_path: Path, no_work: list[str],
                                       capsys: pytest.CaptureFixture[str]) -> None:
    out, needle = _out_cases(tmp_path)[where]
    code, message = _cli(capsys, command, str(OK / "scenario.yaml"), "--out", str(out))
    assert code == 2 and str(out) in message and "--out" in message and needle in message
    assert no_work == []


@pytest.mark.parametrize("command, holds, signature", [
    ("run", "compare", "trials.jsonl"), ("run", "sweep", "sweep.json"),
    ("compare", "run", "trace.jsonl"), ("compare", "sweep", "sweep.json"),
    ("run", "compare-interrupted", "trials.partial.jsonl"),
])
def test_out_onto_another_commands_results_is_refused_before_the_run(
        command: str, holds: str, signature: str, tmp_path: Path, no_work: list[str],
        capsys: pytest.CaptureFixture[str]) -> None:
    # a run's summary used to replace a comparison's, and a comparison's start deleted a sweep's trials
    res = tmp_path / "res"
    res.mkdir()
    files = {"summary.json": '{"kept": true}\n', signature: '{"kept": true}\n'}
    if holds == "sweep":
        files["trials.jsonl"] = '{"kept": true}\n'
    for name, text in files.items():
        (res / name).write_text(text)
    code, message = _cli(capsys, command, str(OK / "scenario.yaml"), "--out", str(res))
    kind = holds.split("-")[0]
    assert code == 2 and f"{res}: --out: the folder holds the results of 'bayesarb {kind}' ({signature})" in message
    assert no_work == [] and {p.name: p.read_text() for p in res.iterdir()} == files


@pytest.mark.parametrize("command", ["run", "compare"])
@pytest.mark.parametrize("held", [("summary.json",), ("traces",), ("summary.json", "traces")])
def test_out_onto_a_folder_of_foreign_results_is_refused_before_the_run(
        command: str, held: tuple[str, ...], tmp_path: Path, no_work: list[str],
        capsys: pytest.CaptureFixture[str]) -> None:
    # a summary.json no command wrote was replaced, and a comparison deleted a traces/ folder
    # of someone else's files with everything in it
    res = tmp_path / "res"
    (res / "traces").mkdir(parents=True) if "traces" in held else res.mkdir()
    files = {"notes.txt": "mine\n", **({"summary.json": '{"mine": true}\n'} if "summary.json" in held else {}),
             **({"traces/kept.jsonl": "{}\n"} if "traces" in held else {})}
    for name, text in files.items():
        (res / name).write_text(text)
    code, message = _cli(capsys, command, str(OK / "scenario.yaml"), "--out", str(res))
    assert code == 2 and f"{res}: --out: the folder holds {' and '.join(held)} that no bayesarb command wrote" in message
    assert no_work == [] and {str(p.relative_to(res)): p.read_text() for p in res.rglob("*") if p.is_file()} == files


@pytest.mark.parametrize("command, odd", [("compare", "trials.partial.jsonl"), ("run", "trace.jsonl")])
def test_a_results_folder_whose_own_file_is_a_folder_is_refused_before_its_summary_goes(
        command: str, odd: str, tmp_path: Path, no_work: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    # begin() used to mark the folder incomplete and delete the old summary, then fail to write
    res = tmp_path / "res"
    (res / odd).mkdir(parents=True)
    (res / "summary.json").write_text('{"kept": true}\n')
    code, message = _cli(capsys, command, str(OK / "scenario.yaml"), "--out", str(res))
    assert code == 2 and f"{res}: --out: {odd} in the folder is not a regular file" in message, message
    assert no_work == [] and (res / "summary.json").read_text() == '{"kept": true}\n'
    assert not (res / "INCOMPLETE").exists()


@pytest.mark.parametrize("command, first", [("run", "trace.jsonl"), ("compare", "trials.jsonl")])
def test_a_rerun_replaces_the_same_commands_results(command: str, first: str, tmp_path: Path,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    res = tmp_path / "res"
    extra = ("--trials", "2", "--no-progress") if command == "compare" else ()
    assert cli.main([command, str(OK / "scenario.yaml"), "--out", str(res), "--seed", "1", *extra]) == 0
    assert (res / first).is_file()
    before = json.loads((res / "summary.json").read_text())
    assert cli.main([command, str(OK / "scenario.yaml"), "--out", str(res), "--seed", "2", *extra]) == 0
    after = json.loads((res / "summary.json").read_text())
    assert before["seed"] == 1 and after["seed"] == 2 and not (res / "INCOMPLETE").exists()
    capsys.readouterr()


@pytest.mark.skipif(os.geteuid() == 0, reason="root can write into any folder")
def test_out_in_an_unwritable_folder_is_checked_before_the_run(tmp_path: Path, no_work: list[str],
                                                                capsys: pytest.CaptureFixture[str]) -> None:
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o500)
    try:
        code, message = _cli(capsys, "run", str(OK / "scenario.yaml"), "--out", str(locked / "results"))
        assert code == 2 and "not writable" in message and no_work == []
    finally:
        locked.chmod(0o700)


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs a /proc file system")
def test_out_in_a_folder_that_refuses_files_is_checked_before_the_run(no_work: list[str],
                                                                      capsys: pytest.CaptureFixture[str]) -> None:
    # /proc passes the permission-bit test even as root, yet no file can be made there
    code, message = _cli(capsys, "run", str(OK / "scenario.yaml"), "--out", "/proc/bayesarb-results")
    assert code == 2 and "/proc" in message and "refuses new files" in message and no_work == []


def test_draw_out_onto_a_folder_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    folder = tmp_path / "net.dot"
    folder.mkdir()
    code, message = _cli(capsys, "draw", str(OK / "bn.yaml"), "--out", str(folder))
    assert code == 2 and "net.dot" in message and "directory of that name exists" in message
    code, message = _cli(capsys, "draw", str(OK / "bn.yaml"), "--out", str(tmp_path / "taken" / "x.dot"))
    assert code == 0  # a missing folder is created
    (tmp_path / "file").write_text("x")
    code, message = _cli(capsys, "draw", str(OK / "bn.yaml"), "--out", str(tmp_path / "file" / "x.dot"))
    assert code == 2 and "is a file, not a directory" in message


@pytest.mark.parametrize("where", ["fifo", "proc", "folder"])
def test_learn_out_is_checked_before_the_traces_are_read(where: str, tmp_path: Path,
                                                         capsys: pytest.CaptureFixture[str],
                                                         monkeypatch: pytest.MonkeyPatch) -> None:
    # learn wrote its network over whatever --out named once EM had run: as root, over a device
    # node such as /dev/full (which the rename replaced with a regular file), and /proc failed last
    from bayesarb.commands import learn

    def read(*args: object, **kw: object) -> None:
        raise AssertionError("the traces were read before --out was checked")

    monkeypatch.setattr(learn, "read_traces", read)
    out = {"fifo": tmp_path / "learned.yaml", "proc": Path("/proc/bayesarb-learned.yaml"),
           "folder": tmp_path}[where]
    if where == "fifo":
        os.mkfifo(out)
    elif where == "proc" and not Path("/proc/self").is_dir():
        pytest.skip("needs a /proc file system")
    code, message = _cli(capsys, "learn", str(OK / "bayes.yaml"), str(tmp_path), "--out", str(out))
    needle = {"fifo": "is not a regular file", "proc": "refuses new files", "folder": "directory of that name"}[where]
    assert code == 2 and f"{out}: --out: " in message and needle in message
    if where == "fifo":
        assert stat.S_ISFIFO(os.stat(out).st_mode)


def test_an_atomic_write_gives_the_mode_of_a_new_file_or_keeps_the_old_one(tmp_path: Path) -> None:
    # every result, trace, page and learned network was written private (0600, mkstemp's mode)
    from bayesarb.fileio import atomic_write_text

    atomic_write_text(tmp_path / "new.json", "{}")
    (tmp_path / "plain.json").write_text("{}")  # what open() gives a new file under this umask
    assert os.stat(tmp_path / "new.json").st_mode == os.stat(tmp_path / "plain.json").st_mode
    os.chmod(tmp_path / "plain.json", 0o640)
    atomic_write_text(tmp_path / "plain.json", "[]")
    assert stat.S_IMODE(os.stat(tmp_path / "plain.json").st_mode) == 0o640


def test_an_atomic_write_never_replaces_a_special_file(tmp_path: Path) -> None:
    from bayesarb.errors import InputError
    from bayesarb.fileio import atomic_write_text

    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    with pytest.raises(InputError, match="is not a regular file"):
        atomic_write_text(fifo, "x")
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)


@pytest.mark.parametrize("argv", [["draw", str(OK / "bn.yaml"), "--out"], ["learn", str(OK / "bayes.yaml"), "x", "--out"],
                                  ["replay", "x", "--out"], ["replay", "x", "--gif"]],
                         ids=["draw", "learn", "replay-out", "replay-gif"])
def test_a_file_out_ending_in_a_slash_is_refused(argv: list[str], tmp_path: Path,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    # the slash was dropped and a file named like the folder was written (draw said "got 'sub'")
    out = f"{tmp_path / 'sub'}/"
    code, message = _cli(capsys, *argv, out)
    assert code == 2 and f"{out}: {argv[-1]}: ends in '/', so it names a folder" in message
    assert not (tmp_path / "sub").exists()


def test_draw_never_writes_onto_the_network_it_draws(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    net = tmp_path / "net.dot"  # a network file may have any name; the drawing used to replace it
    net.write_text((OK / "bn.yaml").read_text())
    kept = net.read_bytes()
    code, message = _cli(capsys, "draw", str(net), "--out", str(net))
    assert code == 2 and f"{net}: --out: would overwrite the network being drawn" in message
    assert net.read_bytes() == kept


@pytest.mark.parametrize("option", ["--out", "--gif"])
def test_replay_never_writes_onto_what_it_replays(option: str, tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    # the page (or animation) used to replace the trace or the summary it was made from
    res = tmp_path / "res"
    assert cli.main(["run", str(OK / "scenario.yaml"), "--out", str(res)]) == 0
    capsys.readouterr()
    kept = {f: f.read_bytes() for f in (res / "trace.jsonl", res / "summary.json")}
    for source, target, named in ((res / "trace.jsonl", res / "trace.jsonl", "the trace"),
                                  (res, res / "summary.json", "summary.json"),
                                  (res, res / "trace.jsonl", "trace.jsonl")):
        code, message = _cli(capsys, "replay", str(source), option, str(target))
        assert code == 2 and f"{target}: {option}: would overwrite {named} of the results" in message, message
    assert all(f.read_bytes() == data for f, data in kept.items())
    code, message = _cli(capsys, "replay", str(res), "--out", str(res / "page.html"))
    assert code == 0 and (res / "page.html").is_file()  # a page beside the results is fine


@pytest.mark.parametrize("arms, needle", [("baseline,baseline", "arm 'baseline' is given twice"),
                                          ("baseline,,proposed", "item 2 of 'baseline,,proposed' is empty")])
def test_replay_arms_is_a_list_without_repeats_or_empty_items(arms: str, needle: str, tmp_path: Path,
                                                             capsys: pytest.CaptureFixture[str],
                                                             monkeypatch: pytest.MonkeyPatch) -> None:
    # a repeat was merged and an empty item dropped without a word, as --engines and --state once did
    from bayesarb.commands import replay

    monkeypatch.setattr(replay, "load_replay", lambda *a, **kw: pytest.fail("the traces were read"))
    code, message = _cli(capsys, "replay", str(tmp_path), "--arms", arms, "--out", str(tmp_path / "p.html"))
    assert code == 2 and f"--arms: {needle}" in message


def test_replay_refuses_an_animation_format_before_reading_the_traces(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    from bayesarb.commands import replay

    def load(*args: object, **kw: object) -> None:
        raise AssertionError("the traces were read before --gif was checked")

    monkeypatch.setattr(replay, "load_replay", load)
    code, message = _cli(capsys, "replay", str(tmp_path / "absent"), "--gif", str(tmp_path / "anim.bmp"))
    assert code == 2 and "anim.bmp: --gif: the animation must be a .gif or an .mp4" in message


# -- results folders that lie -------------------------------------------------------------


def _finished_folder(folder: Path) -> Path:
    """A minimal complete results folder (what ``compare --out`` writes, without traces)."""
    folder.mkdir(parents=True)
    arms = {arm: {"success_rate": rate, "ci95": [rate - 0.1, rate + 0.1], "trials": 10, "successes": int(10 * rate)}
            for arm, rate in (("baseline", 0.5), ("proposed", 0.8))}
    (folder / "summary.json").write_text(json.dumps({"scenario": "x", "trials": 10, "seed": 0, "arms": arms}))
    return folder


def test_plot_draws_a_complete_folder(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    res = _finished_folder(tmp_path / "res")
    code, message = _cli(capsys, "plot", str(res))
    assert code == 0 and (res / "fig2_success.png").exists(), message


@pytest.mark.parametrize("change, key, needle", [
    ({"success_rate": "x"}, "arms.baseline.success_rate", "must be a number in [0, 1], got 'x'"),
    ({"success_rate": 2.5}, "arms.baseline.success_rate", "must be a number in [0, 1], got 2.5"),
    ({"ci95": None}, "arms.baseline.ci95", "must be [lo, hi]"),
    ({"ci95": [0.1]}, "arms.baseline.ci95", "got [0.1]"),
    ({"ci95": "ab"}, "arms.baseline.ci95", "got 'ab'"),
    ({"ci95": [0.9, 0.1]}, "arms.baseline.ci95", "0 <= lo <= success_rate (0.5) <= hi <= 1, got [0.9, 0.1]"),
])
def test_plot_refuses_a_summary_whose_rates_are_not_rates(change: dict, key: str, needle: str, tmp_path: Path,
                                                           capsys: pytest.CaptureFixture[str]) -> None:
    # each used to end in an internal error (a TypeError, IndexError or matplotlib's ValueError)
    res = _finished_folder(tmp_path / "res")
    summary = json.loads((res / "summary.json").read_text())
    summary["arms"]["baseline"].update(change)
    (res / "summary.json").write_text(json.dumps(summary))
    code, message = _cli(capsys, "plot", str(res))
    assert code == 2 and f"{res / 'summary.json'}: {key}: " in message and needle in message, message
    assert not list(res.glob("*.png"))


def test_plot_refuses_an_empty_trace(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    res = _finished_folder(tmp_path / "res")
    (res / "traces").mkdir()
    (res / "traces" / "proposed-7.jsonl").write_text("")  # cut short: it was drawn as an empty figure
    code, message = _cli(capsys, "plot", str(res))
    assert code == 2 and f"{res / 'traces' / 'proposed-7.jsonl'}: empty trace" in message
    assert not list(res.glob("*.png"))


def _sweep_folder(folder: Path, summary: dict) -> Path:
    """A minimal finished sweep folder: its sweep.json and the summary the figures read."""
    folder.mkdir(parents=True)
    (folder / "sweep.json").write_text("{}")
    (folder / "summary.json").write_text(json.dumps(summary))
    return folder


def _sweep_summary() -> dict:
    point = lambda i, v: {"point": i, "values": {"noise": v},  # noqa: E731
                          "arms": {arm: {"successes": i, "trials": 2} for arm in ("baseline", "proposed")}}
    return {"sweep": "s", "arms": ["baseline", "proposed"], "parameters": ["noise"],
            "points": [point(0, 0.02), point(1, 0.08)]}


@pytest.mark.parametrize("change, key, needle", [
    (lambda d: d.update(points="x"), "points", "must be a non-empty list of points"),
    (lambda d: d.update(arms="baseline"), "arms", "must be a non-empty list of names, got 'baseline'"),
    (lambda d: d["points"][1].pop("values"), "points[1].values", "must map every parameter (noise)"),
    (lambda d: d["points"][1]["arms"].pop("proposed"), "points[1].arms.proposed", "got None"),
    (lambda d: d["points"][1]["arms"]["proposed"].update(successes="x"), "points[1].arms.proposed",
     "got successes 'x', trials 2"),
    (lambda d: d["points"][1]["arms"]["proposed"].update(successes=5), "points[1].arms.proposed",
     "successes <= trials), got successes 5, trials 2"),
])
def test_plot_refuses_a_sweep_summary_it_cannot_draw(change: object, key: str, needle: str, tmp_path: Path,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    # each used to end in an internal error (a TypeError or KeyError), or drew a rate above 1
    summary = _sweep_summary()
    assert cli.main(["plot", str(_sweep_folder(tmp_path / "good", summary))]) == 0
    capsys.readouterr()
    change(summary)  # type: ignore[operator]
    res = _sweep_folder(tmp_path / "res", summary)
    code, message = _cli(capsys, "plot", str(res))
    assert code == 2 and f"{res / 'summary.json'}: {key}: " in message and needle in message, message
    assert not list(res.glob("*.png"))


@pytest.mark.parametrize("where", ["a trace of the folder", "the source"])
def test_replay_refuses_a_fifo_without_blocking(where: str, tmp_path: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    # replay opened a FIFO among a folder's traces and waited for a writer forever; a device
    # as the source ended in an internal error (NotADirectoryError)
    res = tmp_path / "res"
    (res / "traces").mkdir(parents=True)
    fifo = res / "traces" / "proposed-5.jsonl"
    os.mkfifo(fifo)
    source = [str(res), "--seed", "5"] if where == "a trace of the folder" else [str(fifo)]
    code, message = _cli(capsys, "replay", *source, "--out", str(tmp_path / "page.html"))
    assert code == 2 and f"{fifo}: is a FIFO (named pipe), not a regular file" in message
    if Path("/dev/zero").exists():
        code, message = _cli(capsys, "replay", "/dev/zero", "--out", str(tmp_path / "page.html"))
        assert code == 2 and "/dev/zero: is a character device" in message


def test_plot_refuses_a_folder_marked_incomplete(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    res = _finished_folder(tmp_path / "res")  # an earlier comparison finished here ...
    mark_incomplete(res, "bayesarb compare started writing here and has not finished")  # ... a new one did not
    code, message = _cli(capsys, "plot", str(res))
    assert code == 2 and str(res) in message and "marked incomplete" in message and INCOMPLETE_MARKER in message
    assert not list(res.glob("*.png"))


def test_plot_refuses_a_folder_without_its_summary(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    res = tmp_path / "res"
    res.mkdir()
    (res / "trials.partial.jsonl").write_text("{}\n")
    code, message = _cli(capsys, "plot", str(res))
    assert code == 2 and "holds no summary.json" in message and not list(res.glob("*.png"))


@pytest.mark.parametrize("bad", ["missing", "incomplete", "a file"])
def test_plot_checks_same_direction_folders_before_writing_any_figure(
        bad: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    res = _finished_folder(tmp_path / "res")
    other = tmp_path / "other"
    if bad == "incomplete":
        _finished_folder(other)
        mark_incomplete(other)
    elif bad == "a file":
        other.write_text("x")
    code, message = _cli(capsys, "plot", str(res), "--same-direction", str(other))
    assert code == 2 and str(other) in message
    assert not list(res.glob("*.png")), "a figure was written before the bad argument was refused"


def test_plot_out_onto_a_file_writes_nothing(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    res = _finished_folder(tmp_path / "res")
    (tmp_path / "taken").write_text("x")
    code, message = _cli(capsys, "plot", str(res), "--out", str(tmp_path / "taken"))
    assert code == 2 and "--out" in message and not list(res.glob("*.png"))


def test_an_interrupted_compare_over_a_finished_one_leaves_a_folder_plot_refuses(
        monkeypatch: pytest.MonkeyPatch, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from test_experiment_fakes import FakeController, write_fake_scenario

    from bayesarb import experiment

    class Interrupted(FakeController):
        def run(self, seed: int, trace: bool = False, on_tick: object = None,  # type: ignore[no-untyped-def]
                truth: bool = False):
            if self.runs >= 2:
                raise KeyboardInterrupt
            return super().run(seed, trace, on_tick, truth=truth)

    path = write_fake_scenario(tmp_path / "sc")
    out = tmp_path / "results"
    monkeypatch.setattr(experiment, "_default_factory", lambda sc, arm: FakeController(sc, arm))
    assert cli.main(["compare", str(path), "--trials", "3", "--jobs", "1", "--no-progress", "--out", str(out)]) == 0
    assert (out / "summary.json").exists() and not (out / INCOMPLETE_MARKER).exists()
    monkeypatch.setattr(experiment, "_default_factory", lambda sc, arm: Interrupted(sc, arm))
    assert cli.main(["compare", str(path), "--trials", "5", "--jobs", "1", "--no-progress", "--out", str(out)]) == 130
    capsys.readouterr()
    # marked incomplete, and the earlier comparison's summary and trials are gone with it
    assert (out / INCOMPLETE_MARKER).exists() and not (out / "summary.json").exists()
    assert not (out / "trials.jsonl").exists() and (out / "trials.partial.jsonl").exists()
    code, message = _cli(capsys, "plot", str(out))
    assert code == 2 and "marked incomplete" in message and not list(out.glob("*.png"))


# -- the YAML loader, against independent counts ------------------------------------------


def _count_expanded(value: object) -> int:
    """Nodes of a constructed document: one per scalar, list and mapping, keys included."""
    if isinstance(value, dict):
        return 1 + sum(1 + _count_expanded(v) for v in value.values())
    if isinstance(value, list):
        return 1 + sum(_count_expanded(v) for v in value)
    return 1


@st.composite
def aliased_documents(draw: st.DrawFn) -> str:
    """A document of anchored lists, each made of scalars and aliases of earlier anchors."""
    lines = []
    for i in range(draw(st.integers(1, 6))):
        items = [str(draw(st.integers(0, 9))) if i == 0 or draw(st.booleans()) else f"*a{draw(st.integers(0, i - 1))}"
                 for _ in range(draw(st.integers(1, 4)))]
        lines.append(f"k{i}: &a{i} [{', '.join(items)}]")
    return "\n".join(lines) + "\n"


@settings(max_examples=60, deadline=None)
@given(aliased_documents())
def test_the_expanded_node_count_is_the_count_of_the_built_document(text: str) -> None:
    loader = _Loader(text)
    node = loader.get_single_node()
    counted = _expanded_size(node, 10**9)
    assert counted == _count_expanded(yaml.safe_load(text))


@given(st.integers(-10**12, 10**12))
def test_integers_read_as_written(n: int) -> None:
    assert parse_yaml(f"v: {n}")["v"] == n
    assert parse_yaml(f"v: 0{abs(n)}")["v"] == abs(n)  # YAML 1.2: a leading zero is decimal, not octal


@given(st.sampled_from(["yes", "no", "on", "off", "y", "n"]), st.sampled_from([str.lower, str.upper, str.title]))
def test_yaml_1_1_booleans_stay_the_strings_written(word: str, case: object) -> None:
    written = case(word)  # type: ignore[operator]
    assert parse_yaml(f"states: [{written}]")["states"] == [written]


def test_true_false_null_and_floats_are_still_read() -> None:
    doc = parse_yaml("a: true\nb: False\nc: ~\nd: 1.5e3\ne: .inf\nf: 0x1F\ng: 0o17\n")
    assert doc == {"a": True, "b": False, "c": None, "d": 1500.0, "e": float("inf"), "f": 31, "g": 15}


@pytest.mark.parametrize("digits", ["1" + "0" * 400, "9" * 5000, "-" + "1" * 400, "0x" + "f" * 300])
def test_an_integer_beyond_any_float_is_refused_by_the_loader(digits: str) -> None:
    # 400 digits used to reach the checks and end in an OverflowError (int to float), 5,000 in
    # Python's ValueError on integers of more than 4,300 digits: both were internal errors
    from bayesarb.errors import InputError

    with pytest.raises(InputError, match=r"line 1, column 4: the integer .* digits\) is too large"):
        parse_yaml(f"v: {digits}\n")
    assert parse_yaml("v: [" + "9" * 300 + ", 0012, -0]\n")["v"] == [int("9" * 300), 12, 0]


def test_a_huge_integer_in_an_evidence_sequence_is_bad_input(tmp_path: Path,
                                                             capsys: pytest.CaptureFixture[str]) -> None:
    rows = tmp_path / "rows.yaml"
    rows.write_text("- side: [" + "1" * 400 + ", 1]\n")
    code, message = _cli(capsys, "infer", str(OK / "bayes.yaml"), "--sequence", str(rows))
    assert code == 2 and f"{rows}: invalid YAML: line 1" in message and "too large" in message


def test_a_duplicate_key_names_both_lines_but_a_merge_may_be_overridden() -> None:
    from bayesarb.errors import InputError

    with pytest.raises(InputError, match=r"line 3.*duplicate key 'x' \(first at line 1\)"):
        parse_yaml("x: 1\ny: 2\nx: 3\n")
    assert parse_yaml("b: &b {x: 1, y: 2}\nm: {<<: *b, x: 5}\n")["m"] == {"x": 5, "y": 2}


# -- limits are documented ------------------------------------------------------------------


def test_every_limit_is_in_docs_limits_md_with_its_value_and_variable() -> None:
    doc = (ROOT / "docs" / "limits.md").read_text(encoding="utf-8")
    for lim in LIMITS.values():
        row = next((line for line in doc.splitlines() if line.startswith(f"| {lim.name} |")), None)
        assert row is not None, f"docs/limits.md has no row for {lim.name!r}"
        assert f"{lim.default:,}" in row, f"{lim.name}: default {lim.default:,} missing from {row!r}"
        assert (lim.env or "none") in row, f"{lim.name}: variable missing from {row!r}"


# -- the real command: exit code, time and memory on the worst cases -----------------------------


HEAVY_CASES = [
    (["validate", str(CORPUS / "scenario_alias_bomb.yaml")], "aliases expanded"),
    (["run", str(CORPUS / "scenario_time_limit_huge.yaml")], "ticks per episode"),
    (["compare", str(OK / "scenario.yaml"), "--trials", "1000000000"], "trials per command"),
    (["validate", str(CORPUS / "bayes_too_many_cells.yaml")], "CPT cells"),
    (["validate", "/dev/zero"], "character device"),
]


# one wrapper process runs the command and reports its exit code, output, wall time and
# peak memory (the children's ru_maxrss, which counts the command alone)
_MEASURE = """
import json, resource, subprocess, sys, time
t = time.monotonic()
proc = subprocess.run([sys.executable, "-m", "bayesarb", *sys.argv[1:]], capture_output=True, text=True, timeout=60)
print(json.dumps({"code": proc.returncode, "message": proc.stdout + proc.stderr, "wall": time.monotonic() - t,
                  "peak_kib": resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss}))
"""


@pytest.mark.parametrize("argv, needle", HEAVY_CASES, ids=lambda v: v if isinstance(v, str) else v[0])
def test_the_real_command_refuses_quickly_and_small(argv: list[str], needle: str) -> None:
    proc = subprocess.run([sys.executable, "-c", _MEASURE, *argv], capture_output=True, text=True, timeout=90)
    got = json.loads(proc.stdout)
    assert got["code"] == 2, got["message"]
    assert needle in got["message"] and "Traceback" not in got["message"]
    assert got["wall"] < 10, f"took {got['wall']:.1f} s"
    assert got["peak_kib"] < 500 * 1024, f"peak memory {got['peak_kib'] / 1024:.0f} MiB"


def test_messages_name_the_limit_in_words_a_user_can_search_for() -> None:
    for lim in LIMITS.values():
        assert re.fullmatch(r"[a-zA-Z ]+", lim.name), lim.name
        assert lim.env is None or re.fullmatch(r"BAYESARB_MAX_[A-Z_]+", lim.env), lim.env


# -- properties of the schema checks, against hand-computed truth ----------------------------


def _valid_doc() -> dict:
    doc = yaml.safe_load((OK / "scenario.yaml").read_text())
    doc["controller"]["behavior_network"] = str(OK / "bn.yaml")
    doc["controller"]["bayesian_network"] = str(OK / "bayes.yaml")
    doc["controller"]["perception_params"] = {"near_threshold": 150, "softness": 40.0}
    doc["sensors"] = {"ir": {"noise": 0.02, "params": {"aperture_deg": 12.5}}}
    return doc


def _numeric_paths(doc: object, prefix: tuple = ()) -> list[tuple]:
    items = doc.items() if isinstance(doc, dict) else enumerate(doc) if isinstance(doc, list) else []
    out: list[tuple] = []
    for key, value in items:
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            out.append(prefix + (key,))
        out.extend(_numeric_paths(value, prefix + (key,)))
    return out


@settings(max_examples=80, deadline=None)
@given(st.data())
def test_a_non_finite_number_anywhere_is_refused_at_its_key_path(data: st.DataObject) -> None:
    from bayesarb.errors import ScenarioError, format_key_path
    from bayesarb.scenario import scenario_from_dict

    doc = _valid_doc()
    path = data.draw(st.sampled_from(_numeric_paths(doc)))
    bad = data.draw(st.sampled_from([float("nan"), float("inf"), float("-inf")]))
    target = doc
    for key in path[:-1]:
        target = target[key]
    target[path[-1]] = bad
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict(doc, file=OK / "scenario.yaml")
    assert f": {format_key_path(path)}: must be a finite number" in str(info.value)


@settings(max_examples=80, deadline=None)
@given(x=st.floats(0.05, 0.95), y=st.floats(0.05, 0.95), ox=st.floats(0.05, 0.95), oy=st.floats(0.05, 0.95),
       d=st.floats(0.02, 0.1))
def test_fixed_starts_are_refused_exactly_when_the_bodies_overlap(x: float, y: float, ox: float, oy: float,
                                                                  d: float) -> None:
    import math

    from bayesarb.errors import ScenarioError
    from bayesarb.scenario import scenario_from_dict

    doc = _valid_doc()
    doc["static_obstacles"] = {"positions": []}
    doc["goal"] = {"x": 0.99, "y": 0.99, "radius": 0.005}
    doc["robot"] = {"start": {"x": x, "y": y}, "diameter": 0.07}
    doc["moving_obstacles"] = [{"motion": "still", "diameter": d, "start": {"x": ox, "y": oy}}]
    inside = all(r <= c <= 1 - r for r, c in ((0.035, x), (0.035, y), (d / 2, ox), (d / 2, oy)))
    if not inside:
        return  # the outside-the-arena check answers first
    overlap = math.hypot(x - ox, y - oy) < 0.035 + d / 2
    try:
        scenario_from_dict(doc, file=OK / "scenario.yaml")
        refused = ""
    except ScenarioError as exc:
        refused = str(exc)
    assert bool(refused) == overlap, refused
    if overlap:
        assert "moving_obstacles[0].start" in refused and "overlaps the robot's start" in refused


@pytest.mark.parametrize("argv, needle", [
    (["engines", "compare", "bayesarb:paper_bayes", "--budget", "nan"], "--budget: must be a finite number"),
    (["engines", "compare", "bayesarb:paper_bayes", "--budget", "0"], "--budget: must be above 0"),
    (["learn", "bayesarb:paper_bayes", "nowhere", "--out", "x.yaml", "--tolerance", "inf"], "--tolerance: must be a finite"),
    (["learn", "bayesarb:paper_bayes", "nowhere", "--out", "x.yaml", "--prior", "-1"], "--prior: must be at least 0"),
    (["learn", "bayesarb:paper_bayes", "nowhere", "--out", "x.yaml", "--iterations", "0"], "--iterations: must be at least 1"),
    (["replay", "nowhere", "--every", "-2"], "--every: must be at least 1"),
    (["compare", str(OK / "scenario.yaml"), "--traces", "-1"], "--traces: must be at least 0"),
    (["compare", str(OK / "scenario.yaml"), "--traces", "5"], "--traces keeps per-tick traces in the results "
     "folder: it needs --out DIR"),  # it used to run every trial and keep no trace
])
def test_numeric_options_are_finite_and_in_range_before_any_work(argv: list[str], needle: str,
                                                                  capsys: pytest.CaptureFixture[str]) -> None:
    code, message = _cli(capsys, *argv)
    assert code == 2 and needle in message and "Traceback" not in message


# -- command-line values read as YAML go through the input files' loader -------------------


@pytest.mark.parametrize("argv", [
    ["run", str(OK / "scenario.yaml"), "--set", "noise=&a [*a]"],
    ["engines", "compare", str(OK / "bayes.yaml"), "--repeats", "1", "--engine-option", "exact.merge_limit=&a [*a]"],
], ids=["set", "engine-option"])
def test_a_recursive_alias_in_a_command_line_value_is_refused_at_once(argv: list[str],
                                                                       capsys: pytest.CaptureFixture[str]) -> None:
    code, message = _cli(capsys, *argv)
    item = argv[-1]
    assert code == 2 and f"{item!r}: the value is not valid YAML" in message and "recursive alias" in message


@pytest.mark.parametrize("key", ["moving_obstacles[{}].speed", "moving_obstacles.{}.speed"])
def test_a_set_index_of_thousands_of_digits_is_bad_input(key: str, capsys: pytest.CaptureFixture[str]) -> None:
    # int() of 5,000 digits raised Python's ValueError: an internal error
    code, message = _cli(capsys, "run", str(OK / "scenario.yaml"), "--set", key.format("9" * 5000) + "=0.1")
    assert code == 2 and "(5,000 digits) is too large" in message and len(message) < 400


def test_set_values_are_yaml_1_2_scalars_as_in_a_file() -> None:
    from bayesarb.overrides import parse_override

    assert parse_override("controller.parameters.theta=1e3").value == 1000.0  # YAML 1.1 read '1e3'
    assert parse_override("name=yes").value == "yes"  # YAML 1.1 read True
    assert parse_override("noise=").value == ""


@pytest.mark.parametrize("key, rest", [
    ("moving_obstacles[0]x", "'x'"),  # was read as moving_obstacles[0].x ('unknown key, did you mean x')
    (".noise", "'.noise'"),
    ("moving_obstacles.[0].speed", "'.[0].speed'"),
])
def test_a_set_key_path_needs_a_dot_before_a_name_and_none_before_an_index(
        key: str, rest: str, capsys: pytest.CaptureFixture[str]) -> None:
    from bayesarb.overrides import parse_override

    code, message = _cli(capsys, "run", str(OK / "scenario.yaml"), "--set", f"{key}=1")
    assert code == 2 and f"--set '{key}=1': cannot read the key path at {rest}" in message, message
    # the two spellings of an index still work
    assert parse_override("moving_obstacles[0].speed=1").path == parse_override("moving_obstacles.0.speed=1").path \
        == ["moving_obstacles", 0, "speed"]
    assert parse_override("static_obstacles.positions[0][1]=1").path == ["static_obstacles", "positions", 0, 1]


@pytest.mark.parametrize("address, needle", [
    # each ended in an internal error inside Dask's client (ValueError), once the scenario was loaded
    ("notaurl", "expected tcp://HOST:PORT with a port of 1 to 65535"),
    ("tcp://", "expected tcp://HOST:PORT"),
    ("tcp://localhost:abc", "expected tcp://HOST:PORT"),
    ("foo://x:1", "unknown address scheme 'foo'"),
    # ... or in a 20 s wait for a port no scheduler can have
    ("tcp://localhost:99999", "a port of 1 to 65535"),
])
@pytest.mark.parametrize("command", ["compare", "sweep"])
def test_a_scheduler_address_is_checked_by_the_parser(command: str, address: str, needle: str,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    target = str(OK / "scenario.yaml") if command == "compare" else str(ROOT / "scenarios" / "sweeps" /
                                                                         "head_on_speed_noise.yaml")
    code, message = _cli(capsys, command, target, "--executor", "dask", "--scheduler", address)
    assert code == 2 and "argument --scheduler: " in message and needle in message, message
    from bayesarb.cli import _scheduler

    for good in ("tcp://10.0.0.5:8786", "localhost:8786", "tls://host:1", "tcp://[::1]:8786", "inproc://x"):
        assert _scheduler(good) == good


@pytest.mark.parametrize("option, needle", [
    (["--arms", "baseline,proposed"], "--arms: --arms picks the two arms of a comparison's per-trial figures"),
    (["--same-direction", "."], "--same-direction takes compare folders, not a sweep"),
])
def test_plot_refuses_a_comparison_option_for_a_sweep_folder(option: list[str], needle: str, tmp_path: Path,
                                                             capsys: pytest.CaptureFixture[str]) -> None:
    # --arms was ignored without a word: the sweep's curves show every arm
    res = _sweep_folder(tmp_path / "res", _sweep_summary())
    code, message = _cli(capsys, "plot", str(res), *option)
    assert code == 2 and needle in message, message
    assert not list(res.glob("*.png"))


@pytest.mark.parametrize("argv, wanted", [
    (("run", "--world", "kinematc"), "--world: unknown world 'kinematc' (did you mean 'kinematic'?)"),
    (("compare", "--engine", "exakt", "--trials", "1"), "--engine: unknown engine 'exakt' (did you mean 'exact'?)"),
    (("explain", "--engine", "pomegranat"), "--engine: unknown engine 'pomegranat' (did you mean 'pomegranate'?)"),
])
def test_an_unknown_world_or_engine_option_is_named_as_the_option(argv: tuple[str, ...], wanted: str, tmp_path: Path,
                                                                  capsys: pytest.CaptureFixture[str]) -> None:
    # it was reported at the scenario file's 'world' / 'controller.engine' key, which the
    # user had not written
    out = ("--out", str(tmp_path / "o")) if argv[0] != "explain" else ()
    code, message = _cli(capsys, argv[0], str(OK / "scenario.yaml"), *argv[1:], *out)
    assert code == 2 and wanted in message and "scenario.yaml" not in message
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("key, value, wanted", [
    ("name", "''", "name: must be a non-empty string, got ''"),
    ("name", '"a\\e[31mb"', "name: must not contain a control character ('\\x1b' at position 1)"),
    ("name", '"a\\0b"', "name: must not contain a control character ('\\x00' at position 1)"),
    ("moving_obstacles[0].name", '"x\\ty"', "moving_obstacles[0].name: must not contain a control character ('\\t'"),
])
def test_a_name_printed_everywhere_has_no_control_character(key: str, value: str, wanted: str,
                                                           capsys: pytest.CaptureFixture[str]) -> None:
    # an escape sequence in a scenario's or an obstacle's name reached the terminal, the
    # summary and every figure; an empty name left tables with a blank heading
    scenario = Path(__file__).resolve().parents[1] / "scenarios" / "families" / "patrol.yaml"
    code, message = _cli(capsys, "run", str(scenario), "--set", f"{key}={value}")
    assert code == 2 and wanted in message, message


@pytest.mark.parametrize("extra, wanted", [
    (("--set", 'arms={"a\\u001b[1mb": {bias: true}}'), "arms.a\\x1b[1mb: an arm name is lowercase letters"),
    (("--set", 'sensors={"i\\u001b[1mr": {noise: 0.1}}'), "sensors.i\\x1b[1mr: unknown sensor 'i\\x1b[1mr'"),
    (("--engine", "ex\x1b[2Jact"), "--engine: unknown engine 'ex\\x1b[2Jact'"),
])
def test_a_key_or_name_quoted_in_a_message_has_its_control_characters_escaped(
        extra: tuple[str, ...], wanted: str, capsys: pytest.CaptureFixture[str]) -> None:
    # the message quoted an unknown key, arm or engine as given: an escape sequence in it
    # cleared the user's terminal or hid the rest of the line
    code, message = _cli(capsys, "run", str(OK / "scenario.yaml"), *extra)
    assert code == 2 and wanted in message, message
    assert "\x1b" not in message


def test_an_evidence_node_quoted_in_a_message_has_its_control_characters_escaped(
        capsys: pytest.CaptureFixture[str]) -> None:
    code, message = _cli(capsys, "infer", str(OK / "bayes.yaml"), "--evidence", "si\x1b[2Jde=left")
    assert code == 2 and "bayes.yaml: --evidence si\\x1b[2Jde=left: unknown evidence node 'si\\x1b[2Jde' " \
        "(did you mean 'side'?)" in message, message
    assert "\x1b" not in message


def test_a_plugin_name_quoted_in_a_problem_has_its_control_characters_escaped(
        capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    from bayesarb.plugins import ENV_ALLOW, reset_host

    monkeypatch.setenv(ENV_ALLOW, "exact,ex\x1b[2Jact")
    reset_host()
    try:
        code, message = _cli(capsys, "plugins")
    finally:
        monkeypatch.delenv(ENV_ALLOW)
        reset_host()
    assert code == 0 and "the allow-list names 'ex\\x1b[2Jact', which is no installed plugin" in message, message
    assert "\x1b" not in message
