"""``bayesarb new-plugin``: the packages it writes install and pass their own tests at
once (end to end, in a temporary environment), their types check under mypy --strict,
and bad input is exit 2."""

from __future__ import annotations

import os
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

from bayesarb.cli import main
from bayesarb.commands.new_plugin import KINDS
from bayesarb.hookspecs import hook_kinds

# the kinds whose hook this bayesarb has (``arm`` needs bayesarb_register_arms)
AVAILABLE = [k for k, spec in KINDS.items() if spec["hook"] in hook_kinds()]


def _site(prefix: Path) -> str:
    return sysconfig.get_path("purelib", vars={"base": str(prefix), "platbase": str(prefix)})


def _python_with(prefix: Path, code: str) -> list[str]:
    """This Python with the packages installed under ``prefix`` on its path (their
    editable path files processed, as in a site directory), running ``code``."""
    return [sys.executable, "-c", f"import site, sys; site.addsitedir({_site(prefix)!r}); {code}"]


@pytest.fixture(scope="module")
def scaffolds(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("new-plugin")
    out = {}
    for kind in AVAILABLE:
        target = root / f"bayesarb-my{kind}"
        assert main(["new-plugin", f"my{kind}", "--kind", kind, "--dir", str(target)]) == 0
        out[kind] = target
    return out


def test_every_kind_installs_and_passes_its_own_tests(scaffolds: dict[str, Path], tmp_path: Path) -> None:
    # a real `pip install -e` of every package, into a prefix of its own so that this
    # environment's plugins stay as they are
    prefix = tmp_path / "prefix"
    env = {k: v for k, v in os.environ.items() if not k.startswith(("BAYESARB_", "PYTEST_"))}
    install = subprocess.run(
        [sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--no-build-isolation", "--prefix", str(prefix),
         *[a for d in scaffolds.values() for a in ("-e", str(d))]],
        capture_output=True, text=True, env=env)
    assert install.returncode == 0, install.stderr[-3000:]
    assert "license" not in install.stderr.lower(), install.stderr  # no deprecated-license warning
    listing = subprocess.run(_python_with(prefix, "from bayesarb.cli import main; sys.exit(main(['plugins', '--json']))"),
                             capture_output=True, text=True, env=env, check=True).stdout
    for kind in scaffolds:
        assert f'"name": "my{kind}"' in listing and f'"plugin": "my{kind}"' in listing, kind
    for kind, folder in scaffolds.items():
        result = subprocess.run(_python_with(prefix, "import pytest; sys.exit(pytest.main(['-q']))"), cwd=folder,
                                capture_output=True, text=True, env=env)
        assert result.returncode == 0, f"{kind}:\n{result.stdout[-3000:]}{result.stderr[-2000:]}"
        last = result.stdout.strip().splitlines()[-1]
        # four Python tests, and the regression scenario's two seeds
        assert "6 passed" in last, f"{kind}: {last}"


def test_the_scaffold_type_checks_strictly(scaffolds: dict[str, Path]) -> None:
    pytest.importorskip("mypy", reason="mypy comes with the test extra: pip install -e '.[test]'")
    folder = scaffolds["behavior"]
    result = subprocess.run([sys.executable, "-m", "mypy", "--strict", "--no-incremental", "src", "tests"],
                            cwd=folder, capture_output=True, text=True)
    # bayesarb's own types must resolve through its editable install (no import-not-found)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "Success" in result.stdout


def test_a_type_error_against_the_register_protocol_is_caught(tmp_path: Path) -> None:
    pytest.importorskip("mypy", reason="mypy comes with the test extra")
    wrong = tmp_path / "wrong.py"
    wrong.write_text(
        "import bayesarb\n"
        "from bayesarb.hookspecs import EngineRegister\n"
        "from bayesarb.interfaces import Behavior\n\n"
        "@bayesarb.hookimpl\n"
        "def bayesarb_register_engines(register: EngineRegister) -> None:\n"
        "    register('oops', Behavior)  # a behavior is not an engine\n")
    result = subprocess.run([sys.executable, "-m", "mypy", "--strict", "--no-incremental", str(wrong)],
                            capture_output=True, text=True)
    assert result.returncode == 1, result.stdout
    assert "EngineRegister" in result.stdout and "import-not-found" not in result.stdout


@pytest.mark.parametrize("argv, message", [
    (["wait", "--kind", "behaviour"], "unknown plugin kind 'behaviour' (did you mean 'behavior'?)"),
    (["Wait!", "--kind", "behavior"], "lowercase letters"),
    (["bayesarb-wait", "--kind", "behavior"], "not the package's"),
    # pip refuses a distribution name (bayesarb-NAME) that does not end in a letter or digit
    (["wait-", "--kind", "behavior"], "ending with a letter or digit, got 'wait-'"),
    (["wait_", "--kind", "behavior"], "ending with a letter or digit, got 'wait_'"),
    (["../wait", "--kind", "behavior"], "lowercase letters"),
])
def test_bad_input_is_exit_2(argv: list[str], message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["new-plugin", *argv, "--dir", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2 and message in err, err


def test_refuses_a_folder_that_is_not_empty(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "keep.txt").write_text("mine")
    assert main(["new-plugin", "wait", "--kind", "behavior", "--dir", str(tmp_path)]) == 2
    assert "not empty" in capsys.readouterr().err
    assert (tmp_path / "keep.txt").read_text() == "mine"
    assert main(["new-plugin", "wait", "--kind", "behavior", "--dir", str(tmp_path), "--force"]) == 0
    assert (tmp_path / "src" / "bayesarb_wait" / "behavior.py").is_file()


def test_a_name_an_installed_plugin_registers_is_a_warning(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # the built-in khepera plugin registers the behavior 'go_straight': a second
    # one would be ignored once installed, so the command says so
    assert main(["new-plugin", "go_straight", "--kind", "behavior", "--dir", str(tmp_path / "a")]) == 0
    err = capsys.readouterr().err
    assert "warning: NAME: behavior 'go_straight' is already registered by plugin 'khepera'" in err
    assert main(["new-plugin", "go_straight", "--kind", "motion", "--dir", str(tmp_path / "b")]) == 0
    assert "warning" not in capsys.readouterr().err


def test_the_templates_ship_inside_the_package() -> None:
    import importlib.resources

    root = importlib.resources.files("bayesarb").joinpath("templates", "plugin")
    for kind in KINDS:
        for part in ("init.py.tmpl", "item.py.tmpl", "scenario.yaml.tmpl", "test_body.tmpl"):
            assert root.joinpath(kind, part).is_file(), (kind, part)
    pyproject = (Path(__file__).resolve().parent.parent / "pyproject.toml").read_text()
    assert '"templates/plugin/**/*"' in pyproject and '"models/*.yaml"' in pyproject
