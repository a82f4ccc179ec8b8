"""The command line for lecturers: python -m flappy bc --env hard --seeds 0-4.

Introduced in the README. Each method trains with the series' recipe
(:mod:`flappy.recipes`) once per training seed, evaluates each over 50
episodes from seed 1000, prints a table of mean ± std and crash causes per
seed and the mean and spread over seeds, and writes the result under results/
(ignored by git), named by its arguments. --json prints the same result as one
JSON object on the last line of stdout; progress goes to stderr.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

import numpy as np

from flappy import __version__, arguments, classroom, files
from flappy.dagger import DAGGER_EPOCHS, DAGGER_ROLLOUT_EPISODES, DAGGER_ROUNDS, RELABELERS
from flappy.data import Demos
from flappy.env import MAX_STEPS
from flappy.evaluate import EVAL_EPISODES, EVAL_SEED, EvalResult
from flappy.flow import SAMPLE_STEPS
from flappy.physics import CRASH_CAUSES, DIFFICULTIES
from flappy.recipes import (
    DEMO_EPISODES,
    FLOW_DEMO_EPISODES,
    FLOW_EPOCHS,
    bc_recipe,
    dagger_recipe,
    flow_recipe,
)
from flappy.train import DEFAULT_EPOCHS

PROG = "python -m flappy"
RESULTS_DIR = Path("results")
STD_DDOF = 0  # the spread over seeds is the population std of the per-seed means (numpy's default)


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


def seed_list(text: str) -> list[int]:
    """argparse type: training seeds as a range ``0-4`` or a list ``0,2,5`` (each in [0, 2**32), no repeats)."""
    words = "must be a range like 0-4 or a list like 0,2,5 of integers in [0, 2**32)"
    try:
        if "-" in text:
            first, last = (int(part) for part in text.split("-"))
            if last < first:
                raise ValueError
            seeds = list(range(first, last + 1))
        else:
            seeds = [int(part) for part in text.split(",")]
        seeds = [arguments.seed("seed", s) for s in seeds]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{words}, got {text!r}") from None
    if len(set(seeds)) != len(seeds):
        raise argparse.ArgumentTypeError(f"names a seed twice: {text!r}")
    return seeds


def add_common(parser: argparse.ArgumentParser, episodes: int, epochs: int) -> None:
    """The options every method takes."""
    parser.add_argument("--env", choices=DIFFICULTIES, required=True, help="difficulty: easy or hard")
    parser.add_argument("--episodes", type=positive_int, default=episodes,
                        help=f"expert demo episodes (default {episodes})")
    parser.add_argument("--epochs", type=positive_int, default=epochs, help=f"training epochs (default {epochs})")
    seeds = parser.add_mutually_exclusive_group()
    seeds.add_argument("--seed", type=seed, help="one training seed: seeds the demos and the training (default 0)")
    seeds.add_argument("--seeds", type=seed_list, metavar="SEEDS",
                       help="several training seeds, 0-4 or 0,2,5: each is trained and evaluated, then the mean and "
                       f"the population std (ddof={STD_DDOF}) of the per-seed means are printed")
    parser.add_argument("--eval-episodes", type=positive_int, default=EVAL_EPISODES,
                        help=f"evaluation episodes (default {EVAL_EPISODES})")
    parser.add_argument("--eval-seed", type=seed, default=EVAL_SEED,
                        help=f"seed of the first evaluation episode (default {EVAL_SEED})")
    parser.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    parser.add_argument("--results-dir", type=arguments.path_type, default=RESULTS_DIR,
                        help=f"where to write the result files (default {RESULTS_DIR}/)")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog=PROG, description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="method", required=True, metavar="METHOD")
    words = "behavior cloning with MSE regression"
    bc = sub.add_parser("bc", help=words, description=words)
    add_common(bc, DEMO_EPISODES, DEFAULT_EPOCHS)
    bc.add_argument("--demos", type=arguments.path_type, metavar="DIR",
                    help="learn from the flights in DIR (every *.flight file, saved by fb.widgets.fly or "
                    "fb.flights.save) instead of the expert's demos; --episodes is then unused")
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
        f"  episode length  {result.mean:7.1f} ± {result.std:.1f}  (cap {MAX_STEPS})",
        f"  success rate    {result.success_rate:7.0%}",
        "  crash causes",
    ]
    lines += [f"    {cause:<13} {result.crash_causes[cause]:4d}" for cause in CRASH_CAUSES]
    return "\n".join(lines)


# The options that make a run, in the order a result file's name gives them, and how the name spells them.
NAMED_OPTIONS = {"episodes": "episodes", "epochs": "epochs", "steps": "steps", "rounds": "rounds",
                 "rollout_episodes": "rollout-episodes", "eval_episodes": "eval-episodes", "eval_seed": "eval-seed"}


def seeds_of(args: argparse.Namespace) -> list[int]:
    """The training seeds of this run: ``--seeds``, or ``--seed`` (default 0)."""
    return args.seeds if args.seeds is not None else [0 if args.seed is None else args.seed]


def settings(args: argparse.Namespace, label: str) -> dict:
    """What made a result: method, difficulty, seeds, episodes, epochs, eval seed, ..., and the package version."""
    made = {"method": args.method, "label": label, "difficulty": args.env, "seeds": seeds_of(args)}
    made |= {name: getattr(args, name) for name in NAMED_OPTIONS if hasattr(args, name)}
    if args.method == "dagger":
        made["relabeler"] = args.relabeler
    if getattr(args, "demos", None) is not None:
        del made["episodes"]  # the flights are the data
        made["demos"] = str(args.demos)
    made |= {"eval_protocol": f"{args.eval_episodes} episodes seeded {args.eval_seed}, {args.eval_seed} + 1, ...",
             "std_over_seeds_ddof": STD_DDOF, "flappy_version": __version__}
    return made


def result_stem(parser: argparse.ArgumentParser, args: argparse.Namespace, label: str) -> str:
    """The result files' name: the label, the difficulty, the seeds and every option not at its default.

    Two runs share a name only if they share every argument, so a run never
    replaces a result made with other arguments.
    """
    seeds, defaults = seeds_of(args), parser.parse_args([args.method, "--env", args.env])
    stem = f"{label}_{args.env}_seed{'s' if len(seeds) > 1 else ''}{arguments.seeds_text(seeds)}"
    if getattr(args, "demos", None) is not None:  # which class: the folder's name, in characters safe in a file name
        stem += "_demos-" + re.sub(r"[^A-Za-z0-9_.-]+", "-", args.demos.resolve().name)[:60]
    for name, spelling in NAMED_OPTIONS.items():
        if hasattr(args, name) and getattr(args, name) != getattr(defaults, name):
            stem += f"_{spelling}{getattr(args, name)}"
    return stem


def seed_row(seed_: int, result: EvalResult, extra: dict) -> dict:
    """One seed's result for the JSON object: seed, mean, std, lengths, success rate, crash causes, extras."""
    return {"seed": seed_, **result.as_dict(), **extra}


def format_seeds(label: str, args: argparse.Namespace, rows: list[dict], over: tuple[float, float]) -> str:
    """The per-seed table and the mean and spread over seeds."""
    lines = [f"{label} on {args.env}, {args.eval_episodes} evaluation episodes from seed {args.eval_seed}, "
             f"training seeds {', '.join(str(r['seed']) for r in rows)}",
             f"  {'seed':>10}  {'length':>15}  {'success':>7}  " + "  ".join(f"{c:>12}" for c in CRASH_CAUSES)]
    for row in rows:
        causes = "  ".join(f"{row['crash_causes'][c]:12d}" for c in CRASH_CAUSES)
        lines.append(f"  {row['seed']:>10}  {row['mean']:7.1f} ± {row['std']:5.1f}  {row['success_rate']:7.0%}  "
                     + causes)
        if "round_means" in row:
            lines.append(f"  {'':>10}  mean per round " + " -> ".join(f"{m:.0f}" for m in row["round_means"])
                         + "  (round 0: BC)")
    lines.append(f"  over {len(rows)} seeds: mean {over[0]:.1f}, std {over[1]:.1f} "
                 f"(population std of the per-seed means, ddof={STD_DDOF})")
    return "\n".join(lines)


def train_one(args: argparse.Namespace, seed_: int, flown: Demos | None = None) -> tuple[EvalResult, dict]:
    """Train and evaluate the method once with training seed ``seed_`` (on ``flown``, a class's flights, if given):
    its result and extra fields."""
    common = {"demo_episodes": args.episodes, "epochs": args.epochs, "seed": seed_,
              "eval_episodes": args.eval_episodes, "eval_seed": args.eval_seed, "progress": True}
    if args.method == "bc":
        return bc_recipe(args.env, demos=flown, **common).result, {}
    if args.method == "flow":
        return flow_recipe(args.env, steps=args.steps, **common).result, {}
    run = dagger_recipe(args.env, relabeler=args.relabeler, rounds=args.rounds,
                        rollout_episodes=args.rollout_episodes, **common)
    return run.result, {"round_means": run.means}


def label_of(args: argparse.Namespace) -> str:
    if getattr(args, "demos", None) is not None:
        return "bc-flights"
    return f"dagger-{args.relabeler}" if args.method == "dagger" else args.method


def load_flights(parser: argparse.ArgumentParser, args: argparse.Namespace, argv: list[str]
                 ) -> tuple[Demos | None, dict]:
    """The class's flights of ``--demos DIR`` as demos, and what the JSON says of them; refused in one line."""
    if getattr(args, "demos", None) is None:
        return None, {}
    if any(word == "--episodes" or word.startswith("--episodes=") for word in argv):
        parser.error("--episodes counts the expert's demo episodes; with --demos the flights in the folder are "
                     "the data: leave --episodes out")
    try:
        flown = classroom.load_folder(args.demos, difficulty=args.env)
    except classroom.FlightError as error:
        parser.error(f"--demos: {error}")
    print(flown.summary(), file=sys.stderr)
    data = {"folder": str(args.demos), "flights": len(flown.flights),
            "pilots": sorted({f.pilot for f in flown.flights}),
            "ends": {end: sum(f.end == end for f in flown.flights) for end in sorted({f.end for f in flown.flights})},
            "skipped_shorter_than_a_chunk": [f.path.name for f in flown.skipped],
            "gaps_taken": flown.gap_counts()}
    return classroom.to_demos(flown), data


def check_seeds(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """Every training seed leaves room for the seeds derived from it, checked before any training."""
    room = max(args.episodes - 1, getattr(args, "rounds", 0))  # demo episode i: seed + i; DAgger round k: seed + k
    name = "--seeds" if args.seeds is not None else "--seed"
    for s in seeds_of(args):
        try:
            arguments.seed(name, s, room=room)
        except ValueError as error:
            parser.error(str(error))


def run(argv: list[str] | None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    check_seeds(parser, args)
    flown, data = load_flights(parser, args, sys.argv[1:] if argv is None else argv)
    label, seeds = label_of(args), seeds_of(args)
    stem = args.results_dir / result_stem(parser, args, label)
    try:
        files.check_writable(args.results_dir, f"--results-dir {args.results_dir}")
    except OSError as error:
        parser.error(str(error))
    rows = []
    for n, seed_ in enumerate(seeds, start=1):
        if len(seeds) > 1:
            print(f"{label} on {args.env}: training seed {seed_} ({n} of {len(seeds)})", file=sys.stderr)
        result, extra = train_one(args, seed_, flown)
        rows.append(seed_row(seed_, result, extra))
    means = np.array([row["mean"] for row in rows])
    over = (float(means.mean()), float(means.std(ddof=STD_DDOF)))
    summary = {**settings(args, label), "per_seed": rows, "mean_over_seeds": over[0], "std_over_seeds": over[1]}
    if data:
        summary["data"] = data
    if len(seeds) == 1:
        table = format_table(label, result)
        if "round_means" in extra:
            table += "\n  mean per round  " + " -> ".join(f"{m:.0f}" for m in extra["round_means"]) + "  (round 0: BC)"
        table += f"\n  training seed {seeds[0]}"
    else:
        table = format_seeds(label, args, rows, over)
    json_path, txt_path = stem.with_suffix(".json"), stem.with_suffix(".txt")
    meta = "\n".join(f"# {key}: {value}" for key, value in settings(args, label).items())
    files.write_together({json_path: (json.dumps(summary, indent=1) + "\n").encode(),
                          txt_path: (table + "\n" + meta + "\n").encode()})
    if args.json:
        print(f"written to {txt_path} and {json_path.name}", file=sys.stderr)
        print(json.dumps(summary))
    else:
        print(table)
        print(f"written to {txt_path} and {json_path.name}")
    return 0


def main(argv: list[str] | None = None) -> int:
    return files.run_tool(PROG, lambda: run(argv))


if __name__ == "__main__":
    sys.exit(main())
