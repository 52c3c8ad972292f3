"""The ``bayesarb`` command line (DESIGN §8 is its contract).

Start-up imports nothing heavy: each sub-command's module is imported only when that
sub-command runs. Exit codes: 0 success, 1 a run that failed its expectation, 2 bad
input or usage (a one-screen message naming the file, key path and problem).
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from collections.abc import Sequence

__all__ = ["main", "build_parser"]


def _add_json(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true", help="print machine-readable JSON")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="bayesarb",
        description="Probabilistic behavior arbitration: behavior networks biased by Bayesian inference.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    p = sub.add_parser("plugins", help="list installed plugins and what they register")
    _add_json(p)

    p = sub.add_parser("validate", help="check scenario, Bayesian network and behavior network files")
    p.add_argument("files", nargs="+", metavar="FILE")
    _add_json(p)

    p = sub.add_parser("infer", help="posterior marginals of a Bayesian network")
    p.add_argument("network", metavar="NETWORK")
    p.add_argument("--evidence", action="append", default=[], metavar="NODE=STATE", help="hard evidence")
    p.add_argument("--soft", action="append", default=[], metavar="NODE=p,q,...", help="soft evidence (likelihoods)")
    p.add_argument("--engine", default="exact", metavar="NAME")
    _add_json(p)

    p = sub.add_parser("engines", help="inference engines")
    esub = p.add_subparsers(dest="engines_command", metavar="SUBCOMMAND")
    esub.required = True
    pc = esub.add_parser("compare", help="agreement and timing of every installed engine")
    pc.add_argument("network", metavar="NETWORK")
    pc.add_argument("--evidence", action="append", default=[], metavar="NODE=STATE")
    pc.add_argument("--soft", action="append", default=[], metavar="NODE=p,q,...")
    pc.add_argument("--random-evidence", type=int, default=0, metavar="N", help="N seeded random evidence rows")
    pc.add_argument("--seed", type=int, default=0)
    pc.add_argument("--repeats", type=int, default=200, metavar="N", help="single queries timed per engine")
    _add_json(pc)

    p = sub.add_parser("run", help="run one episode of a scenario")
    p.add_argument("scenario", metavar="SCENARIO")
    p.add_argument("--seed", type=int, default=None)
    p.add_argument("--engine", default=None, metavar="NAME")
    p.add_argument("--world", default=None, metavar="NAME")
    p.add_argument("--arm", default="proposed", metavar="NAME",
                   help="a registered or scenario-defined arm (proposed = with the Bayesian bias; "
                   "baseline = behavior network alone, β ≡ 0)")
    p.add_argument("--out", default=None, metavar="DIR")
    p.add_argument("--truth", action="store_true", help="with --out: add the world's true situation (nearest moving and static body) to every trace row")
    _add_json(p)

    p = sub.add_parser("compare", help="arms side by side on the same seeds (default: baseline and proposed)")
    p.add_argument("scenario", metavar="SCENARIO")
    p.add_argument("--arms", default=None, metavar="A,B,...",
                   help="registered or scenario-defined arms (default: baseline,proposed; "
                   "`bayesarb plugins` lists the registered ones)")
    p.add_argument("--reference", default=None, metavar="ARM",
                   help="the arm every other is tested against (default: baseline, else the first)")
    p.add_argument("--trials", type=int, default=60)
    p.add_argument("--seed", type=int, default=None)
    p.add_argument("--jobs", type=int, default=None, help="worker processes (default: all cores)")
    p.add_argument("--engine", default=None, metavar="NAME")
    p.add_argument("--world", default=None, metavar="NAME")
    p.add_argument("--out", default=None, metavar="DIR")
    p.add_argument("--truth", action="store_true", help="with --out: add the world's true situation (nearest moving and static body) to every trace row")
    p.add_argument("--traces", type=int, default=None, metavar="N",
                   help="with --out: keep the per-tick traces of the first N trials of each arm (default 3)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    _add_json(p)

    p = sub.add_parser(
        "plot", help="PNG figures from a results folder",
        description="PNG counterparts of the paper's figures from a 'bayesarb compare --out' folder: "
        "fig2_success.png (success rates with 95% Wilson intervals, a bar per arm), fig3_behaviors_angles.png "
        "(behaviors and heading of two arms from the same start), fig4_trajectory.png (the second arm's "
        "trajectory with the avoidances circled, beside the behavior over time) and, with --same-direction, "
        "fig5_same_direction.png.")
    p.add_argument("results", metavar="RESULTS_DIR")
    p.add_argument("--out", default=None, metavar="DIR", help="where to write (default: RESULTS_DIR)")
    p.add_argument("--arms", default=None, metavar="A,B",
                   help="the two arms of the per-trial figures 3 and 4 (default: baseline,proposed)")
    p.add_argument("--same-direction", nargs="+", default=[], metavar="DIR",
                   help="compare --out folders of the same-direction scenarios (for example "
                   "same_direction_left.yaml and same_direction_right.yaml): one column each in "
                   "fig5_same_direction.png")

    p = sub.add_parser("explain", help="why a behavior won at a tick")
    p.add_argument("scenario", metavar="SCENARIO")
    p.add_argument("--seed", type=int, default=None)
    p.add_argument("--tick", type=int, default=None, help="default: the first tick with an avoidance")
    p.add_argument("--arm", default="proposed", metavar="NAME", help="a registered or scenario-defined arm")
    p.add_argument("--engine", default=None, metavar="NAME")
    _add_json(p)

    p = sub.add_parser("spread", help="run a behavior network alone on fixed propositions")
    p.add_argument("network", metavar="BEHAVIOR_NETWORK")
    p.add_argument("--state", default="", metavar="P,Q,...", help="the true propositions")
    p.add_argument("--ticks", type=int, default=10)
    p.add_argument("--bias", action="append", default=[], metavar="MODULE=x")
    p.add_argument("--dynamics", default="maes", metavar="NAME")
    _add_json(p)

    p = sub.add_parser("learn", help="learn a Bayesian network's CPTs from traces with ground truth")
    p.add_argument("network", metavar="NETWORK", help="the starting network (structure, states and effects are kept)")
    p.add_argument("traces", nargs="+", metavar="TRACES",
                   help="trace files (.jsonl) or run/compare --out folders, recorded with --truth")
    p.add_argument("--out", required=True, metavar="LEARNED.yaml")
    p.add_argument("--prior", type=float, default=10.0, metavar="ESS",
                   help="Dirichlet prior: equivalent sample size in ticks (default 10; 0: maximum likelihood)")
    p.add_argument("--prior-mean", choices=["network", "uniform"], default="network",
                   help="the prior's mean: the starting network's CPTs (BDe, default) or uniform (BDeu)")
    p.add_argument("--learn", default=None, metavar="NODE,...", help="learn only these nodes (default: all)")
    p.add_argument("--keep", default=None, metavar="NODE,...", help="keep these nodes' CPTs as they are")
    p.add_argument("--iterations", type=int, default=50, metavar="N", help="most EM iterations (default 50)")
    p.add_argument("--tolerance", type=float, default=1e-6, metavar="NATS",
                   help="EM stops when the objective gains less than this per tick (default 1e-6)")
    p.add_argument("--evaluate", nargs="+", default=None, metavar="HELDOUT",
                   help="held-out traces: compare the starting and the learned network on them")
    _add_json(p)

    p = sub.add_parser("draw", help="draw a behavior network's links (PNG) or export DOT")
    p.add_argument("network", metavar="NETWORK")
    p.add_argument("--out", required=True, metavar="FILE", help="FILE.png or FILE.dot")
    p.add_argument("--state", default="", metavar="P,Q,...", help="true propositions (for successor links)")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    name = args.command if args.command != "engines" else "engines_" + args.engines_command
    from .errors import BayesarbError

    try:
        module = importlib.import_module(f"bayesarb.commands.{name}")
        return int(module.run(args) or 0)
    except BayesarbError as exc:
        print(f"bayesarb {args.command}: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0
    except Exception as exc:  # a bug, not bad input: one line, traceback on request
        if os.environ.get("BAYESARB_DEBUG"):
            raise
        print(
            f"bayesarb {args.command}: internal error: {type(exc).__name__}: {exc} "
            "(set BAYESARB_DEBUG=1 for the traceback)",
            file=sys.stderr,
        )
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
