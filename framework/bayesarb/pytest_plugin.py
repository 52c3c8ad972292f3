"""pytest plugin: scenario files with an ``expect:`` block become test items.

(The collector is being built; this module registers the configuration options.)
"""

from __future__ import annotations

from typing import Any

__all__ = ["pytest_addoption"]


def pytest_addoption(parser: Any) -> None:
    parser.addini("bayesarb_scenarios", "scenario files or folders (globs allowed) collected as tests",
                  type="linelist", default=[])
    parser.addoption("--bayesarb-scenarios", action="append", default=[], metavar="PATH",
                     help="scenario files or folders (globs allowed) collected as tests")
