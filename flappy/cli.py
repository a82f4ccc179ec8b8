"""The command line for lecturers: python -m flappy bc --env hard.

Introduced in the README. Each method trains with the series' recipe
(:mod:`flappy.recipes`), evaluates over 50 episodes, prints a table of
mean ± std and crash causes, and writes the result under results/
(ignored by git). --json prints the same result as one JSON object.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from flappy import arguments
from flappy.dagger import DAGGER_EPOCHS, DAGGER_ROLLOUT_EPISODES, DAGGER_ROUNDS, RELABELERS
from flappy.evaluate import EVAL_SEED, EvalResult
from flappy.flow import SAMPLE_STEPS
from flappy.physics import CRASH_CAUSES, DIFFICULTIES
from flappy.recipes import (
    DEMO_EPISODES,
    EVAL_EPISODES,
    FLOW_DEMO_EPISODES,
    FLOW_EPOCHS,
    bc_recipe,
    dagger_recipe,
    flow_recipe,
)
from flappy.train import DEFAULT_EPOCHS

RESULTS_DIR = Path("results")


def positive_int(text: str) -> int:
    """argparse type: a whole number >= 1."""
    try:
        return arguments.positive_int("value", int(text))
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text!r}") from None


def seed(text: str) -> int:
    """argparse type: a seed, a whole number in [0, 2**32)."""
    try:
        return arguments.seed("seed", int(text))
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer in [0, 2**32), got {text!r}") from None


def add_common(parser: argparse.ArgumentParser, episodes: int, epochs: int) -> None:
    """The options every method takes."""
    parser.add_argument("--env", choices=DIFFICULTIES, required=True, help="difficulty: easy or hard")
    parser.add_argument("--episodes", type=positive_int, default=episodes,
                        help=f"expert demo episodes (default {episodes})")
    parser.add_argument("--epochs", type=positive_int, default=epochs, help=f"training epochs (default {epochs})")
    parser.add_argument("--seed", type=seed, default=0, help="seeds the demos and the training (default 0)")
    parser.add_argument("--eval-episodes", type=positive_int, default=EVAL_EPISODES,
                        help=f"evaluation episodes (default {EVAL_EPISODES})")
    parser.add_argument("--eval-seed", type=seed, default=EVAL_SEED,
                        help=f"seed of the first evaluation episode (default {EVAL_SEED})")
    parser.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    parser.add_argument("--results-dir", type=Path, default=RESULTS_DIR,
                        help=f"where to write the result files (default {RESULTS_DIR}/)")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m flappy", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="method", required=True, metavar="METHOD")
    words = "behavior cloning with MSE regression"
    bc = sub.add_parser("bc", help=words, description=words)
    add_common(bc, DEMO_EPISODES, DEFAULT_EPOCHS)
    words = "a flow-matching policy: samples one gap instead of averaging both"
    flow = sub.add_parser("flow", help=words, description=words)
    add_common(flow, FLOW_DEMO_EPISODES, FLOW_EPOCHS)
    flow.add_argument("--steps", type=positive_int, default=SAMPLE_STEPS,
                      help=f"Euler steps per sample (default {SAMPLE_STEPS})")
    words = "DAgger from the BC policy, relabelled by an expert"
    dagger = sub.add_parser("dagger", help=words, description=words)
    add_common(dagger, DEMO_EPISODES, DAGGER_EPOCHS)
    dagger.add_argument("--relabeler", choices=RELABELERS, default="deterministic",
                        help="who labels the visited states: deterministic (always the upper gap, the fix) or "
                        "stochastic (a coin flip, the control); default deterministic")
    dagger.add_argument("--rounds", type=positive_int, default=DAGGER_ROUNDS,
                        help=f"relabelling rounds (default {DAGGER_ROUNDS})")
    dagger.add_argument("--rollout-episodes", type=positive_int, default=DAGGER_ROLLOUT_EPISODES,
                        help=f"policy episodes relabelled per round (default {DAGGER_ROLLOUT_EPISODES})")
    return parser


def format_table(label: str, result: EvalResult) -> str:
    """The result as a small plain-text table."""
    lines = [
        f"{label} on {result.difficulty}, {len(result.lengths)} episodes",
        f"  episode length  {result.mean:7.1f} ± {result.std:.1f}  (cap 1000)",
        f"  success rate    {result.success_rate:7.0%}",
        "  crash causes",
    ]
    lines += [f"    {cause:<13} {result.crash_causes[cause]:4d}" for cause in CRASH_CAUSES]
    return "\n".join(lines)


def writable_results_dir(parser: argparse.ArgumentParser, folder: Path) -> Path:
    """``folder``, created if need be, or a parser error before any training if it cannot be written."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        parser.error(f"--results-dir {folder}: cannot create it ({error.strerror})")
    if not os.access(folder, os.W_OK):
        parser.error(f"--results-dir {folder}: cannot write into it")
    return folder


def report(args: argparse.Namespace, label: str, result: EvalResult, table: str, extra: dict) -> None:
    """Write ``results/<label>_<env>.txt`` and ``.json`` and print the table or the JSON object."""
    summary = {"method": args.method, **result.as_dict(), **extra}
    stem = args.results_dir / f"{label}_{args.env}"
    stem.with_suffix(".json").write_text(json.dumps(summary, indent=1) + "\n")
    stem.with_suffix(".txt").write_text(table + "\n")
    if args.json:
        print(json.dumps(summary))
    else:
        print(table)
        print(f"written to {stem}.txt and .json")


def run_bc(args: argparse.Namespace) -> None:
    run = bc_recipe(args.env, demo_episodes=args.episodes, epochs=args.epochs, seed=args.seed,
                    eval_episodes=args.eval_episodes, eval_seed=args.eval_seed, progress=True)
    report(args, "bc", run.result, format_table("bc", run.result), {})


def run_flow(args: argparse.Namespace) -> None:
    run = flow_recipe(args.env, demo_episodes=args.episodes, epochs=args.epochs, steps=args.steps, seed=args.seed,
                      eval_episodes=args.eval_episodes, eval_seed=args.eval_seed, progress=True)
    report(args, "flow", run.result, format_table("flow", run.result), {"steps": args.steps})


def run_dagger(args: argparse.Namespace) -> None:
    run = dagger_recipe(args.env, relabeler=args.relabeler, rounds=args.rounds,
                        rollout_episodes=args.rollout_episodes, demo_episodes=args.episodes, epochs=args.epochs,
                        seed=args.seed, eval_episodes=args.eval_episodes, eval_seed=args.eval_seed, progress=True)
    label = f"dagger-{args.relabeler}"
    table = format_table(label, run.result)
    table += "\n  mean per round  " + " -> ".join(f"{m:.0f}" for m in run.means) + "  (round 0: BC)"
    report(args, label, run.result, table, {"relabeler": args.relabeler, "round_means": run.means})


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    writable_results_dir(parser, args.results_dir)
    {"bc": run_bc, "flow": run_flow, "dagger": run_dagger}[args.method](args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
