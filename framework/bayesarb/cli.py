"""The ``bayesarb`` command line (DESIGN §8 is its contract).

Start-up imports nothing heavy: each sub-command's module is imported only when that
sub-command runs. Exit codes: 0 success, 1 a run that failed its expectation, 2 bad
input or usage (a one-screen message naming the file, key path and problem).
"""

from __future__ import annotations

import argparse
import importlib
import math
import os
import sys
from collections.abc import Callable, Sequence

__all__ = ["main", "build_parser"]


def _add_json(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true", help="print machine-readable JSON")


#: the largest seed any command accepts (the scenario schema's bound too)
MAX_SEED = 2**63 - 1


def _integer(minimum: int, limit_name: str | None = None, maximum: int | None = None) -> Callable[[str], int]:
    """An argparse type: an integer >= ``minimum`` and within a documented limit, so that
    a bad value is refused (exit 2) before any work starts."""

    def parse(text: str) -> int:
        try:
            value = int(text.strip().replace("_", ""))
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be at least {minimum}, got {value}")
        if maximum is not None and value > maximum:
            raise argparse.ArgumentTypeError(f"must be at most {maximum}, got {value}")
        if limit_name is not None:
            from .errors import InputError
            from .limits import limit  # light: the limits table only

            lim = limit(limit_name)
            try:
                bound = lim.value
            except InputError as exc:  # the variable that raises the limit is itself bad
                raise argparse.ArgumentTypeError(str(exc)) from None
            if value > bound:
                raise argparse.ArgumentTypeError(
                    f"{value:,} is above the limit of {bound:,} {lim.unit} ({lim.name}; {lim.how_to_raise()})")
        return value

    parse.__name__ = "integer"
    return parse


def _number(minimum: float, *, above: bool = False) -> Callable[[str], float]:
    """An argparse type: a finite number >= ``minimum`` (> with ``above``), so that NaN,
    infinities and out-of-range values are refused (exit 2) before any work starts."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"must be a finite number, got {text!r}")
        if value < minimum or (above and value == minimum):
            raise argparse.ArgumentTypeError(f"must be {'above' if above else 'at least'} {minimum:g}, got {text!r}")
        return value

    parse.__name__ = "number"
    return parse


def _path(text: str) -> str:
    """An argparse type for a file or folder argument: unchanged, but one with a name longer
    than the file system allows is refused here (every later check would end in an OSError)."""
    from .limits import path_problem  # light: the limits table only

    problem = path_problem(text)
    if problem:
        raise argparse.ArgumentTypeError(problem)
    return text


def _seed(text: str) -> int:
    try:
        return _integer(0, maximum=MAX_SEED)(text)
    except argparse.ArgumentTypeError:
        raise argparse.ArgumentTypeError(f"a seed is a non-negative integer below 2**63, got {text!r}") from None


#: the address schemes of a Dask scheduler (``distributed.comm``'s backends)
SCHEDULER_SCHEMES = ("tcp", "tls", "ws", "wss", "ucx", "inproc")


def _scheduler(text: str) -> str:
    """An argparse type for ``--scheduler``: ``[SCHEME://]HOST:PORT`` (``tcp`` when no
    scheme is given) with a port of 1 to 65535, or ``inproc://NAME`` -- checked here, as a
    malformed address failed inside Dask's client once the work had started."""
    scheme, sep, rest = text.strip().partition("://")
    if not sep:
        scheme, rest = "tcp", text.strip()
    if scheme not in SCHEDULER_SCHEMES:
        raise argparse.ArgumentTypeError(f"unknown address scheme {scheme!r} in {text!r}; known: "
                                         f"{', '.join(SCHEDULER_SCHEMES)} (e.g. tcp://HOST:8786)")
    if scheme == "inproc":
        if not rest:
            raise argparse.ArgumentTypeError(f"an inproc address needs a name, got {text!r}")
        return text
    host, colon, port = rest.rpartition(":")
    if not colon or not host.strip("[]") or not port.isdigit() or not 1 <= int(port) <= 65535:
        raise argparse.ArgumentTypeError(f"expected {scheme}://HOST:PORT with a port of 1 to 65535 "
                                         f"(e.g. {scheme}://10.0.0.5:8786), got {text!r}")
    return text


def _add_set(p: argparse.ArgumentParser) -> None:
    p.add_argument("--set", action="append", default=[], metavar="KEY.PATH=VALUE", dest="overrides",
                   help="override any scenario key before it is checked, e.g. --set noise=0.1, "
                   "--set controller.engine_options.max_iterations=50, --set moving_obstacles[0].speed=0.05 "
                   "(VALUE is read as YAML; repeatable)")


def _version() -> str:
    from . import __version__

    return f"bayesarb {__version__}"


def _add_executor(p: argparse.ArgumentParser) -> None:
    p.add_argument("--jobs", type=_integer(1, "worker processes"), default=None,
                   help="worker processes (default: all cores; with --executor dask, LocalCluster workers)")
    p.add_argument("--executor", choices=["local", "dask"], default="local",
                   help="local processes (default) or Dask (pip install 'bayesarb[dask]'; docs/scaling.md)")
    p.add_argument("--scheduler", type=_scheduler, default=None, metavar="ADDR",
                   help="with --executor dask: an existing scheduler (tcp://HOST:PORT) instead of a LocalCluster")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="bayesarb",
        description="Probabilistic behavior arbitration: behavior networks biased by Bayesian inference.",
    )
    parser.add_argument("--version", action="version", version=_version())
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    p = sub.add_parser("plugins", help="list installed plugins and what they register")
    p.add_argument("--hooks", action="store_true", help="list every hook a plugin can implement instead")
    _add_json(p)

    p = sub.add_parser("new-plugin", help="write a new plugin package, ready to install and test",
                       description="Write an installable plugin package NAME (pyproject.toml with the entry "
                       "point, the hook implementation, a conformance test, a regression scenario with an "
                       "expect: block, a README). Then: pip install -e NAME[test] && cd NAME && pytest")
    p.add_argument("name", metavar="NAME", help="the plugin's name, e.g. 'wait' (package bayesarb-wait, module bayesarb_wait)")
    p.add_argument("--kind", required=True, metavar="KIND",
                   help="behavior, sensor, engine, world, perception, motion (or arm, with the arms hook)")
    p.add_argument("--dir", type=_path, default=None, metavar="DIR", help="where to write the package (default: ./bayesarb-NAME)")
    p.add_argument("--force", action="store_true", help="write into DIR even if it exists and is not empty")

    p = sub.add_parser("validate", help="check scenario, Bayesian network and behavior network files")
    p.add_argument("files", type=_path, nargs="+", metavar="FILE")
    _add_json(p)

    p = sub.add_parser("infer", help="posterior marginals of a Bayesian network")
    p.add_argument("network", type=_path, metavar="NETWORK")
    p.add_argument("--evidence", action="append", default=[], metavar="NODE=STATE", help="hard evidence")
    p.add_argument("--soft", action="append", default=[], metavar="NODE=p,q,...", help="soft evidence (likelihoods)")
    p.add_argument("--sequence", type=_path, default=None, metavar="FILE",
                   help="a YAML list of evidence rows, one per tick (NODE: STATE hard, NODE: [p, q, ...] soft); "
                        "a temporal network is filtered through them")
    p.add_argument("--engine", default="exact", metavar="NAME")
    _add_json(p)

    p = sub.add_parser("engines", help="inference engines")
    esub = p.add_subparsers(dest="engines_command", metavar="SUBCOMMAND")
    esub.required = True
    pc = esub.add_parser("compare", help="agreement and timing of every installed engine")
    pc.add_argument("network", type=_path, metavar="NETWORK")
    pc.add_argument("--evidence", action="append", default=[], metavar="NODE=STATE")
    pc.add_argument("--soft", action="append", default=[], metavar="NODE=p,q,...")
    pc.add_argument("--rows", "--random-evidence", type=_integer(0, "random evidence rows"), default=0, metavar="N",
                    dest="random_evidence", help="N seeded random evidence rows")
    pc.add_argument("--seed", type=_seed, default=0)
    pc.add_argument("--repeats", type=_integer(1, "timed repeats"), default=200, metavar="N",
                    help="single queries timed per engine")
    pc.add_argument("--engines", default=None, metavar="A,B,...", help="the engines to compare (default: all installed)")
    pc.add_argument("--engine-option", action="append", default=[], metavar="NAME.KEY=VALUE",
                    help="an option for one engine's factory, e.g. pomegranate.max_iter=50 (VALUE read as YAML)")
    pc.add_argument("--budget", type=_number(0, above=True), default=60.0, metavar="SECONDS",
                    help="time budget per engine; an engine over it skips the rest of its measurements (default 60)")
    pc.add_argument("--no-progress", action="store_true", help="no progress bar")
    _add_json(pc)

    p = sub.add_parser("run", help="run one episode of a scenario")
    p.add_argument("scenario", type=_path, metavar="SCENARIO")
    p.add_argument("--seed", type=_seed, default=None)
    p.add_argument("--engine", default=None, metavar="NAME")
    p.add_argument("--world", default=None, metavar="NAME")
    p.add_argument("--arm", default="proposed", metavar="NAME",
                   help="a registered or scenario-defined arm (proposed = with the Bayesian bias; "
                   "baseline = behavior network alone, β ≡ 0)")
    p.add_argument("--out", type=_path, default=None, metavar="DIR")
    p.add_argument("--truth", action="store_true", help="with --out: add the world's true situation (nearest moving and static body) to every trace row")
    _add_set(p)
    _add_json(p)

    p = sub.add_parser("compare", help="arms side by side on the same seeds (default: baseline and proposed)")
    p.add_argument("scenario", type=_path, metavar="SCENARIO")
    p.add_argument("--arms", default=None, metavar="A,B,...",
                   help="registered or scenario-defined arms (default: baseline,proposed; "
                   "`bayesarb plugins` lists the registered ones)")
    p.add_argument("--reference", default=None, metavar="ARM",
                   help="the arm every other is tested against (default: baseline, else the first)")
    p.add_argument("--trials", type=_integer(1, "trials per command"), default=60)
    p.add_argument("--seed", type=_seed, default=None)
    _add_executor(p)
    p.add_argument("--engine", default=None, metavar="NAME")
    p.add_argument("--world", default=None, metavar="NAME")
    p.add_argument("--out", type=_path, default=None, metavar="DIR")
    p.add_argument("--truth", action="store_true", help="with --out: add the world's true situation (nearest moving and static body) to every trace row")
    p.add_argument("--traces", type=_integer(0, "trials per command"), default=None, metavar="N",
                   help="with --out: keep the per-tick traces of the first N trials of each arm (default 3)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    _add_set(p)
    _add_json(p)

    p = sub.add_parser(
        "sweep", help="run arms over a grid or random samples of scenario parameters",
        description="Run a sweep file (docs/sweeps.md): the scenario's arms at every point of a parameter "
        "grid or of random samples. Trials go to --out DIR/trials.jsonl as each ends; --resume runs only "
        "the missing ones.")
    p.add_argument("sweep", type=_path, metavar="SWEEP_FILE")
    p.add_argument("--out", type=_path, default=None, metavar="DIR", help="results folder (new or empty, or with --resume)")
    p.add_argument("--resume", action="store_true", help="continue the sweep in --out: run only missing trials")
    p.add_argument("--dry-run", action="store_true", help="print the points and the trial count, run nothing")
    _add_executor(p)
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    _add_json(p)

    p = sub.add_parser(
        "plot", help="PNG figures from a results folder",
        description="PNG counterparts of the paper's figures from a 'bayesarb compare --out' folder: "
        "fig2_success.png (success rates with 95% Wilson intervals, a bar per arm), fig3_behaviors_angles.png "
        "(behaviors and heading of two arms from the same start), fig4_trajectory.png (the second arm's "
        "trajectory with the avoidances circled, beside the behavior over time) and, with --same-direction, "
        "fig5_same_direction.png.")
    p.add_argument("results", type=_path, metavar="RESULTS_DIR")
    p.add_argument("--out", type=_path, default=None, metavar="DIR", help="where to write (default: RESULTS_DIR)")
    p.add_argument("--arms", default=None, metavar="A,B",
                   help="the two arms of the per-trial figures 3 and 4 (default: baseline,proposed)")
    p.add_argument("--same-direction", type=_path, nargs="+", default=[], metavar="DIR",
                   help="compare --out folders of the same-direction scenarios (for example "
                   "same_direction_left.yaml and same_direction_right.yaml): one column each in "
                   "fig5_same_direction.png")

    p = sub.add_parser("explain", help="why a behavior won at a tick")
    p.add_argument("scenario", type=_path, metavar="SCENARIO")
    p.add_argument("--seed", type=_seed, default=None)
    p.add_argument("--tick", type=_integer(0, "ticks per episode"), default=None,
                   help="default: the first tick with an avoidance")
    p.add_argument("--arm", default="proposed", metavar="NAME", help="a registered or scenario-defined arm")
    p.add_argument("--engine", default=None, metavar="NAME")
    _add_set(p)
    _add_json(p)

    p = sub.add_parser(
        "replay", help="one trial's episode as an interactive HTML page or an animation",
        description="A self-contained HTML page (no server, no network) of one trial, its arms side by "
        "side from the same start: the arena, the sensors, every module's activation, β, the effect "
        "nodes' posteriors, events and timelines, with a time slider; or the arena and behavior "
        "timeline as a GIF/MP4.")
    p.add_argument("source", type=_path, metavar="RESULTS_DIR_OR_TRACE",
                   help="a 'compare --out' or 'run --out' folder, or one trace .jsonl")
    p.add_argument("--seed", type=_seed, default=None, help="the trial (default: the first traced in every arm)")
    p.add_argument("--arms", default=None, metavar="A,B", help="arms to show (default: every arm traced)")
    p.add_argument("--out", type=_path, default=None, metavar="PAGE.html")
    p.add_argument("--gif", type=_path, default=None, metavar="ANIM.gif", help="an animation: .gif, or .mp4 with ffmpeg")
    p.add_argument("--every", type=_integer(1), default=None, metavar="N",
                   help="animation: one frame every N ticks (default: at most 150 frames)")

    p = sub.add_parser("spread", help="run a behavior network alone on fixed propositions")
    p.add_argument("network", type=_path, metavar="BEHAVIOR_NETWORK")
    p.add_argument("--state", default="", metavar="P,Q,...", help="the true propositions")
    p.add_argument("--ticks", type=_integer(1, "spread ticks"), default=10)
    p.add_argument("--bias", action="append", default=[], metavar="MODULE=x")
    p.add_argument("--dynamics", default="maes", metavar="NAME")
    _add_json(p)

    p = sub.add_parser("learn", help="learn a Bayesian network's CPTs from traces with ground truth")
    p.add_argument("network", type=_path, metavar="NETWORK", help="the starting network (structure, states and effects are kept)")
    p.add_argument("traces", type=_path, nargs="+", metavar="TRACES",
                   help="trace files (.jsonl) or run/compare --out folders, recorded with --truth")
    p.add_argument("--out", type=_path, required=True, metavar="LEARNED.yaml")
    p.add_argument("--prior", type=_number(0), default=10.0, metavar="ESS",
                   help="Dirichlet prior: equivalent sample size in ticks (default 10; 0: maximum likelihood)")
    p.add_argument("--prior-mean", choices=["network", "uniform"], default="network",
                   help="the prior's mean: the starting network's CPTs (BDe, default) or uniform (BDeu)")
    p.add_argument("--learn", default=None, metavar="NODE,...", help="learn only these nodes (default: all)")
    p.add_argument("--keep", default=None, metavar="NODE,...", help="keep these nodes' CPTs as they are")
    p.add_argument("--iterations", type=_integer(1), default=50, metavar="N", help="most EM iterations (default 50)")
    p.add_argument("--tolerance", type=_number(0), default=1e-6, metavar="NATS",
                   help="EM stops when the objective gains less than this per tick (default 1e-6)")
    p.add_argument("--evaluate", type=_path, nargs="+", default=None, metavar="HELDOUT",
                   help="held-out traces: compare the starting and the learned network on them")
    _add_json(p)

    p = sub.add_parser("draw", help="draw a behavior network's links (PNG) or export DOT")
    p.add_argument("network", type=_path, metavar="NETWORK")
    p.add_argument("--out", type=_path, required=True, metavar="FILE", help="FILE.png or FILE.dot")
    p.add_argument("--state", default="", metavar="P,Q,...", help="true propositions (for successor links)")
    return parser


def _check_plugin_options(args: argparse.Namespace) -> None:
    """A ``--world`` or ``--engine`` that names no installed plugin is refused as the option
    the user typed (applied to the scenario, it was reported at the file's ``world`` or
    ``controller.engine`` key, which the file may not even set)."""
    if args.command not in ("run", "compare", "explain"):
        return
    from .plugins import get_host

    for option in ("world", "engine"):
        value = getattr(args, option, None)
        if value is not None:
            get_host().get(option, value, key_path=f"--{option}")


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse has printed the usage and the problem (exit 2), or --help (0)
        return exc.code if isinstance(exc.code, int) else 2
    name = args.command if args.command != "engines" else "engines_" + args.engines_command
    name = name.replace("-", "_")
    from .errors import BayesarbError, printable

    try:
        from .limits import check_limit_variables

        check_limit_variables()  # a bad BAYESARB_MAX_* is exit 2 whatever the command needs
        _check_plugin_options(args)
        module = importlib.import_module(f"bayesarb.commands.{name}")
        return int(module.run(args) or 0)
    except BayesarbError as exc:
        print(printable(f"bayesarb {args.command}: error: {exc}"), file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0
    except Exception as exc:  # a bug, not bad input: one line, traceback on request
        from .limits import env_switch

        try:
            debug = env_switch("BAYESARB_DEBUG")
        except BayesarbError:  # neither on nor off: the traceback is what was asked for
            debug = True
        if debug:
            raise
        print(
            f"bayesarb {args.command}: internal error: {type(exc).__name__}: {exc} "
            "(set BAYESARB_DEBUG=1 for the traceback)",
            file=sys.stderr,
        )
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
