"""A class's flights as one data set: a folder of ``.flight`` files, windowed and learned from like the expert's demos.

Introduced in notebook 06. Students fly the bird (``fb.widgets.fly``) and save
their flights into one folder; :func:`load_folder` replays every file there
(:mod:`flappy.flights`), :func:`to_demos` windows them into (state, chunk) pairs
exactly as ``collect_demos`` windows the expert's, and the BC recipe learns from
them (``python -m flappy bc --env hard --demos DIR``). :func:`scripted_class`
flies stand-in pilots, for tests and for a notebook run without a class.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from flappy import arguments, files
from flappy import physics as ph
from flappy.chunking import ACTION_CHUNK
from flappy.data import Demos, demos_from_episodes, run_expert
from flappy.env import MAX_STEPS
from flappy.evaluate import EvalResult
from flappy.expert import DeterministicExpert, Expert
from flappy.flights import SUFFIX, Flight, FlightError, digest, load, replay, save
from flappy.losses import mse_loss
from flappy.policies import BCPolicy
from flappy.recipes import bc_recipe


@dataclass
class Class:
    """A folder of flights: what a class flew, ready to window into demos.

    Attributes:
        folder: where they were read.
        difficulty: the one difficulty of every flight.
        flights: the flights used for training (``length >= ACTION_CHUNK``).
        skipped: those shorter than one chunk, kept in the folder but not used.
        chunk: the chunk length the flights are windowed into.
    """

    folder: Path
    difficulty: str
    flights: list[Flight]
    skipped: list[Flight]
    chunk: int = ACTION_CHUNK

    @property
    def episodes(self) -> list:
        """The flights' replayed :class:`~flappy.rollout.Episode` records, in file order (as ``Demos.episodes``)."""
        return [f.episode for f in self.flights]

    def gap_counts(self) -> list[dict]:
        """At each double pipe any flight passed: how many flights took the upper and the lower opening.

        Returns:
            ``[{"pipe": k, "upper": n, "lower": m}, ...]`` by pipe index.
        """
        counts: dict[int, dict] = {}
        for flight in self.flights:
            for k, side in flight.gaps_taken().items():
                counts.setdefault(k, {"pipe": k, "upper": 0, "lower": 0})[side] += 1
        return [counts[k] for k in sorted(counts)]

    def summary(self) -> str:
        """Two or three lines: flights, pilots, how they ended, the gaps taken, what was skipped."""
        ends: dict[str, int] = {}
        for flight in self.flights:
            ends[flight.end] = ends.get(flight.end, 0) + 1
        pilots = sorted({f.pilot for f in self.flights})
        lines = [f"{self.folder}: {len(self.flights)} {self.difficulty} flights, {len(pilots)} pilots; ends: "
                 + ", ".join(f"{end} {n}" for end, n in sorted(ends.items()))]
        gaps = self.gap_counts()
        if gaps:
            lines.append("  gaps taken, up/down: " + ", ".join(f"pipe {g['pipe']} {g['upper']}/{g['lower']}"
                                                              for g in gaps[:4]) + (", ..." if len(gaps) > 4 else ""))
        if self.skipped:
            lines.append(f"  skipped {len(self.skipped)} shorter than one chunk ({self.chunk} steps): "
                         + ", ".join(f.path.name for f in self.skipped))
        return "\n".join(lines)

    def __repr__(self) -> str:
        return f"Class({self.difficulty!r}: {len(self.flights)} flights, {len(self.skipped)} skipped)"


def load_folder(folder: Path | str, difficulty: str | None = None, chunk: int = ACTION_CHUNK) -> Class:
    """Every ``*.flight`` file in ``folder`` (not its subfolders), replayed: a :class:`Class`.

    Refused with one line (a :class:`FlightError`): a folder that is missing, holds
    no flight file or only flights shorter than one chunk, any file that does not
    replay, or flights of two difficulties (or not of ``difficulty`` when given).
    A flight shorter than ``chunk`` steps has no whole chunk to learn: it is kept in the
    folder and listed in ``skipped`` (with 20-step chunks none is: the quickest crash takes 37 steps).
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise FlightError(f"{folder}: not a folder of flights ({'a file' if folder.exists() else 'it does not exist'})")
    if difficulty is not None:
        difficulty = ph.check_difficulty(difficulty)
    paths = sorted(p for p in folder.iterdir() if p.suffix == SUFFIX and p.is_file())
    if not paths:
        raise FlightError(f"{folder}: holds no {SUFFIX} files; save flights there with fb.widgets.fly(folder=...) "
                          "or fb.flights.save")
    flights = [load(p) for p in paths]
    kinds = sorted({f.difficulty for f in flights})
    if len(kinds) > 1 or (difficulty is not None and kinds != [difficulty]):
        odd = next(f for f in flights if f.difficulty != (difficulty or flights[0].difficulty))
        allowed = f"only {difficulty!r} flights" if difficulty else "flights of one difficulty"
        raise FlightError(f"{odd.path}: a {odd.difficulty!r} flight, but this folder may hold {allowed} "
                          f"(found {', '.join(kinds)}); move it to a folder of its own")
    chunk = arguments.positive_int("chunk", chunk)
    used = [f for f in flights if f.length >= chunk]
    if not used:
        raise FlightError(f"{folder}: every flight is shorter than one chunk ({chunk} steps), "
                          "so there is nothing to learn from")
    return Class(folder, kinds[0], used, [f for f in flights if f.length < chunk], chunk)


def to_demos(flights: Class | list[Flight], window: Callable | None = None) -> Demos:
    """Window flights into (state, chunk) pairs exactly as the expert's demos are windowed.

    The same :func:`flappy.data.demos_from_episodes` as ``collect_demos``.

    Args:
        flights: a :class:`Class` (its flights long enough to learn from) or a list of flights.
        window: the windowing function, :func:`flappy.data.window_chunks` by default
            (notebook 06 passes the student's own).
    """
    chunk = flights.chunk if isinstance(flights, Class) else ACTION_CHUNK
    flights = flights.flights if isinstance(flights, Class) else list(flights)
    if not flights:
        raise ValueError("no flights to learn from")
    kinds = {f.difficulty for f in flights}
    if len(kinds) > 1:
        raise ValueError(f"flights of one difficulty make one data set, got {sorted(kinds)}")
    return demos_from_episodes([f.episode for f in flights], kinds.pop(), chunk=chunk, window=window)


def pilots(upper: int, lower: int, difficulty: str = "hard") -> dict[str, Expert]:
    """Scripted stand-ins for a class: ``upper`` pilots who always take the upper gap, ``lower`` the lower.

    Each is the expert made to choose one side (:class:`~flappy.expert.DeterministicExpert`):
    it hovers at the midpoint of a double pipe, then commits to its side. Named
    ``up0, up1, ...`` and ``low0, low1, ...``.
    """
    upper, lower = arguments.count("upper", upper), arguments.count("lower", lower)
    if upper + lower == 0:
        raise ValueError("a class needs at least one pilot: upper + lower >= 1")
    return {**{f"up{i}": DeterministicExpert(difficulty) for i in range(upper)},
            **{f"low{i}": DeterministicExpert(difficulty, side="lower") for i in range(lower)}}


def _holds(path: Path, pilot: str, seed: int) -> bool:
    """Whether ``path`` is already this scripted pilot's flight of this seed, whole (read as text: no replay).

    Another file of that name is not: :func:`flappy.flights.save` then refuses to replace it.
    """
    try:
        record = json.loads(path.read_text(encoding="utf-8"))
        return (record.get("pilot"), record.get("seed")) == (pilot, seed) and record.get("digest") == digest(
            [float(x) for x in record.get("targets")])
    except (OSError, ValueError, TypeError, AttributeError):
        return False


def scripted_class(folder: Path | str, pilots: dict[str, Expert], difficulty: str = "hard",
                   flights_each: int = 1, seed: int = 0) -> Path:
    """Fly a scripted class and save its flights into ``folder``: stand-ins for students (notebook 06, the tests).

    Running it again writes nothing new: a file that is there already with the same
    flight is kept, and a different file of the same name (somebody's) is never
    replaced (``FileExistsError``).

    Args:
        folder: where the ``.flight`` files go (created if need be).
        pilots: ``{name: expert}``, for example :func:`pilots` ``(5, 5)``.
        flights_each: flights per pilot; pilot ``j``'s flight ``i`` is seeded ``seed + j * flights_each + i``.
        seed: the first episode's seed.

    Returns:
        ``folder``.
    """
    folder = files.check_writable(folder, f"folder {folder}")
    difficulty = ph.check_difficulty(difficulty)
    flights_each = arguments.positive_int("flights_each", flights_each)
    seed = arguments.seed("seed", seed, room=max(len(pilots) * flights_each - 1, 0))
    for j, (name, expert) in enumerate(pilots.items()):
        if not isinstance(expert, Expert) or expert.difficulty != difficulty:
            raise ValueError(f"pilot {name!r} must be an fb.Expert for {difficulty!r}, got {expert!r}")
        expert.reseed()
        for i in range(flights_each):
            episode_seed = seed + j * flights_each + i
            path = folder / f"{name}-{difficulty}-seed{episode_seed}{SUFFIX}"
            if _holds(path, name, episode_seed):
                continue
            (episode,) = run_expert(expert, 1, episode_seed)
            targets = np.round(episode.actions.astype(np.float64), 4)  # the widget's resolution
            save(path, difficulty=difficulty, seed=episode_seed, targets=targets, pilot=name)
    return folder


def hovering_flights(folder: Path | str, levels: tuple[float, ...] = (0.3, 0.5, 0.7), seed: int = 100,
                     difficulty: str = "hard") -> Path:
    """Flights flown badly: pilot ``hoverK`` holds one height (``levels[K]``) until the bird hits pipe 0.

    A class's data holds such flights too; BC imitates them like the others.
    Flight ``K`` is seeded ``seed + K``; as :func:`scripted_class`, nothing is replaced.
    """
    folder = files.check_writable(folder, f"folder {folder}")
    for k, level in enumerate(levels):
        level = float(arguments.actions("level", level))
        episode = replay(difficulty, seed + k, np.full(MAX_STEPS, level), stop_at_crash=True)
        path = folder / f"hover{k}-{difficulty}-seed{seed + k}{SUFFIX}"
        if not _holds(path, f"hover{k}", seed + k):
            save(path, difficulty=difficulty, seed=seed + k, targets=np.full(episode.length, level), pilot=f"hover{k}")
    return folder


# The four scripted classes of notebook 06 and of the `classes` control: ten pilots who agree on the upper gap,
# ten split five and five, and each with three flights flown badly added.
EXAMPLE_CLASSES = {"agreed": (10, 0, False), "split": (5, 5, False),
                   "agreed + 3 bad flights": (10, 0, True), "split + 3 bad flights": (5, 5, True)}


def example_classes(root: Path | str, labels: tuple[str, ...] = tuple(EXAMPLE_CLASSES)) -> dict[str, Path]:
    """Fly the scripted classes of :data:`EXAMPLE_CLASSES` named in ``labels`` into folders under ``root``.

    Returns:
        ``{label: folder}``.
    """
    unknown = [label for label in labels if label not in EXAMPLE_CLASSES]
    if unknown:
        raise ValueError(f"no example class {unknown[0]!r}; choose from {', '.join(map(repr, EXAMPLE_CLASSES))}")
    root, made = Path(root), {}
    for label in labels:
        upper, lower, bad = EXAMPLE_CLASSES[label]
        folder = root / label.replace(" + 3 bad flights", "-and-bad")
        scripted_class(folder, pilots(upper, lower))
        if bad:
            hovering_flights(folder)
        made[label] = folder
    return made


def bc_over_seeds(flown: Class, seeds: tuple[int, ...] = (0, 1, 2, 3, 4), *, make_policy: Callable = BCPolicy,
                  loss_fn: Callable = mse_loss, window: Callable | None = None, progress: bool = True
                  ) -> dict[int, EvalResult]:
    """BC on a class's flights, once per training seed, each evaluated with the series' protocol.

    The BC recipe (:func:`flappy.recipes.bc_recipe`) with the class's flights as its
    demos: the numbers equal ``python -m flappy bc --env hard --demos DIR --seeds 0-4``.

    Args:
        flown: the class (:func:`load_folder`). seeds: training seeds.
        make_policy, loss_fn, window: the policy class, the loss and the windowing
            function; notebook 06 passes the student's own.

    Returns:
        ``{seed: EvalResult}`` with recorded episodes.
    """
    if not isinstance(flown, Class):
        raise ValueError(f"flown must be a class of flights from fb.classroom.load_folder, got {flown!r}")
    seeds = [arguments.seed("seed", s) for s in seeds]
    demos = to_demos(flown, window=window)
    return {s: bc_recipe(flown.difficulty, demos=demos, seed=s, make_policy=make_policy, loss_fn=loss_fn,
                         record=True, progress=progress).result for s in seeds}


def seeds_table(results: dict[int, EvalResult]) -> str:
    """Per-seed scores and where the crashes were, and the mean ± population std over seeds (ddof=0)."""
    lines = [f"{'seed':>4}  {'mean':>5}  {'crashes':>7}  {'in a wall':>9}"]
    for s, r in results.items():
        lines.append(f"{s:>4}  {r.mean:5.0f}  {r.crashes:7d}  {r.crash_causes['between_gaps']:9d}")
    means = np.array([r.mean for r in results.values()])
    crashed = sum(r.crashes for r in results.values())
    wall = sum(r.crash_causes["between_gaps"] for r in results.values())
    lines.append(f"over {len(results)} seeds: {means.mean():.0f} ± {means.std():.0f} (population std), "
                 f"{wall} of {crashed} crashes in a wall")
    return "\n".join(lines)
