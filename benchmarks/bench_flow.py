"""The two fixes of notebook 07 on this machine: flow matching and DAgger, timed.

    python benchmarks/bench_flow.py            # the README's figures
    python benchmarks/bench_flow.py --quick    # a smoke run: every step on 2 episodes, 1 epoch, 1 DAgger round

- flow training: ``flow_recipe("hard")``'s demos and training (50 expert
  episodes, 30 epochs of batch 512, one torch thread);
- flow sampling: one batched query of 50 states, and a whole 50-episode
  evaluation, at several numbers of Euler steps (with the mean episode length
  each reaches: one step draws the mean chunk, like BC);
- DAgger: ``fb.dagger`` from the BC recipe's policy with each relabeller, per round.
"""

from __future__ import annotations

import argparse
import time

import torch

import flappy as fb
from flappy.cpu import small_net_cpu
from flappy.evaluate import EVAL_EPISODES
from flappy.flow import SAMPLE_STEPS
from flappy.recipes import FLOW_DEMO_EPISODES, FLOW_EPOCHS, bc_recipe, flow_recipe
from flappy.train import DEFAULT_EPOCHS


def timed(fn, *args, **kwargs):
    """``fn(*args, **kwargs)`` and its wall time in seconds."""
    start = time.perf_counter()
    out = fn(*args, **kwargs)
    return out, time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true",
                        help="a smoke run: 2 demo and evaluation episodes, 1 epoch, 1 DAgger round (no timing)")
    args = parser.parse_args()
    epochs = 1 if args.quick else FLOW_EPOCHS
    episodes = 2 if args.quick else FLOW_DEMO_EPISODES  # demo episodes of the flow recipe
    evals = 2 if args.quick else EVAL_EPISODES
    small = {"rounds": 1, "rollout_episodes": 2, "epochs": 1, "eval_episodes": 2} if args.quick else {}
    print(f"torch {torch.__version__}, {torch.get_num_threads()} default threads")

    demos, collect_s = timed(fb.collect_demos, "hard", episodes=episodes, seed=0)
    run, total_s = timed(flow_recipe, "hard", demo_episodes=episodes, epochs=epochs, eval_episodes=None)
    policy = run.policy
    print(f"\nflow training (hard, {len(run.demos)} pairs, {epochs} epochs of batch 512)")
    print(f"  collect {episodes} expert episodes   {collect_s:6.2f} s")
    print(f"  train                        {run.history.seconds:6.1f} s  "
          f"({run.history.seconds / epochs:.2f} s/epoch, loss {run.history.final_loss:.4f})")
    print(f"  recipe without evaluation    {total_s:6.1f} s")

    states = torch.as_tensor(demos.states[:50])
    print(f"\n{'Euler steps':>11} {'query of 50 (ms)':>17} {f'{evals}-episode eval (s)':>20} {'hard mean':>10}")
    for steps in (1, 5, 10, 20):
        policy.steps = steps
        with small_net_cpu(), torch.no_grad():
            policy(states)  # warm up
            query_s = min(timed(lambda: [policy(states) for _ in range(20)])[1] for _ in range(5))  # best of 5
        result, eval_s = timed(fb.evaluate, policy, "hard", episodes=evals)
        print(f"{steps:11d} {query_s / 20 * 1e3:17.2f} {eval_s:20.2f} {result.mean:10.0f}")
    policy.steps = SAMPLE_STEPS

    bc_epochs = 1 if args.quick else DEFAULT_EPOCHS
    start, bc_s = timed(bc_recipe, "hard", epochs=bc_epochs, eval_episodes=None)  # what dagger_recipe starts from
    print(f"\nBC start (the recipe, no evaluation): {bc_s:.1f} s")
    print(f"{'DAgger (hard)':<24} {'total (s)':>9} {'s per round':>12}  mean per round (0 = BC)")
    for relabeler in ("deterministic", "stochastic"):
        dag, dag_s = timed(fb.dagger, start.policy, start.demos, relabeler, **small)
        curve = " -> ".join(f"{m:.0f}" for m in dag.means)
        print(f"{relabeler:<24} {dag_s:9.1f} {dag_s / len(dag.histories):12.1f}  {curve}")


if __name__ == "__main__":
    main()
