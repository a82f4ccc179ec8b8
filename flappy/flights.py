"""Flights: a pilot's own demonstrations, one small file each, replayed by the env.

Introduced in notebook 06, where a class flies the bird (``fb.widgets.fly``) and
its pooled flights train BC (:mod:`flappy.classroom`). A flight file holds only what the pilot chose: the
difficulty, the seed of the episode and the target height of every step. Its
states are never stored: :func:`load` recomputes them by replaying the targets in
:class:`~flappy.env.FlappyBirdEnv` from the seed, so the env is the one physics,
and a file that does not replay as it says it ended (edited, cut short, written
under other physics, another difficulty) is refused with one line naming it.

A file is JSON, named ``*.flight``::

    {"flappy_flight": 1, "physics": "3f0c...", "difficulty": "hard", "seed": 7,
     "pilot": "ada", "length": 412, "end": "between_gaps", "digest": "9a1b...", "targets": [0.5, ...]}

``end`` is the crash cause, or ``"cap"`` for a flight that reached 1000 steps;
``digest`` a hash of the targets, so that a damaged or hand-edited file is caught
even where its targets would still replay.
"""

from __future__ import annotations

import hashlib
import json
import re
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np

from flappy import arguments, files
from flappy import physics as ph
from flappy.env import MAX_STEPS, FlappyBirdEnv
from flappy.rollout import Episode

SUFFIX = ".flight"
FORMAT = 1  # the "flappy_flight" field: the layout of the file
CAP = "cap"  # the "end" of a flight that reached MAX_STEPS
PILOT_NAME = re.compile(r"[A-Za-z0-9_-]{1,40}")


class FlightError(ValueError):
    """A flight file or a flight folder that cannot be used, said in one line that names it."""


@cache
def physics_fingerprint() -> str:
    """A short hash of how the env moves: a fixed probe flight in both modes, replayed here.

    Written into every flight file and compared on load, so a file flown under
    other physics (another version of the package) is refused even where it would
    happen to replay. The probe's targets are exact binary fractions, so the hash
    is the same on every CPU.
    """
    digest = hashlib.sha256()
    for difficulty in ph.DIFFICULTIES:
        targets = ((np.arange(600) * 37) % 64) / 128 + 0.25  # 0.25 .. 0.74, hopping
        episode = replay(difficulty, 12345, targets, stop_at_crash=True)
        digest.update(difficulty.encode())
        digest.update(np.ascontiguousarray(episode.obs).tobytes())
        digest.update(np.ascontiguousarray(episode.gaps).tobytes())
    return digest.hexdigest()[:16]


def replay(difficulty: str, seed: int, targets: np.ndarray, *, stop_at_crash: bool = False) -> Episode:
    """Fly ``targets`` in a :class:`~flappy.env.FlappyBirdEnv` reset with ``seed``: the recorded episode.

    The episode ends on a crash, at ``MAX_STEPS``, or when the targets run out,
    whichever comes first. Without ``stop_at_crash`` it is an error for targets to
    remain after the episode ended (a flight holds no steps after its end).

    Args:
        difficulty: ``"easy"`` or ``"hard"``. seed: the episode's seed.
        targets: ``(T,)`` the target heights the pilot chose, in [0, 1].

    Returns:
        an :class:`~flappy.rollout.Episode` (``crash_cause`` None if it did not crash).
    """
    env = FlappyBirdEnv(difficulty)
    obs, info = env.reset(seed=seed)
    obs_rows, ys, vs, actions = [obs], [env.bird_y], [info["velocity"]], []
    cause = None
    for t, target in enumerate(targets):
        if len(actions) == MAX_STEPS or cause is not None:
            if stop_at_crash:
                break
            raise FlightError(f"the flight ended at step {t} but holds {len(targets)} targets")
        obs, _, terminated, _, info = env.step(float(target))
        obs_rows.append(obs)
        ys.append(env.bird_y)
        vs.append(info["velocity"])
        actions.append(min(max(float(target), 0.0), 1.0))
        if terminated:
            cause = info["crash_cause"]
    gaps = env.gaps
    return Episode(
        obs=np.array(obs_rows, dtype=np.float32), actions=np.array(actions, dtype=np.float32),
        bird_y=np.array(ys), velocity=np.array(vs), gaps=gaps[~np.isnan(gaps[:, 0])],
        length=len(actions), crash_cause=cause,
    )


@dataclass
class Flight:
    """One pilot's flight, its states recomputed by the env.

    Attributes:
        difficulty, seed, pilot: as saved.
        targets: ``(T,)`` float64, the target of every step, as the pilot chose it.
        episode: the replayed :class:`~flappy.rollout.Episode` (``obs (T + 1, 4)``, ``actions (T,)``, ...).
        path: the file it was read from (None before it is saved).
    """

    difficulty: str
    seed: int
    pilot: str
    targets: np.ndarray
    episode: Episode
    path: Path | None = None

    @property
    def length(self) -> int:
        return self.episode.length

    @property
    def end(self) -> str:
        """The crash cause, or ``"cap"`` if it reached 1000 steps."""
        return self.episode.crash_cause or CAP

    def gaps_taken(self) -> dict[int, str]:
        """Which opening it flew through at each double pipe it passed: ``{pipe index: "upper" | "lower"}``."""
        return gaps_taken(self.episode)

    def __repr__(self) -> str:
        where = f" from {self.path.name}" if self.path else ""
        return f"Flight({self.pilot!r}, {self.difficulty!r}, seed {self.seed}: {self.length} steps, {self.end}{where})"


def gaps_taken(episode: Episode) -> dict[int, str]:
    """``{pipe index: "upper" | "lower"}`` for every double pipe ``episode`` passed.

    The opening is the one nearer the bird's centre on the step the pipe's centre
    passed the bird (``pipe_x <= BIRD_X``).
    """
    passed = int(ph.pipes_passed(np.array([episode.length]))[0])
    taken = {}
    for k in range(min(passed, len(episode.gaps))):
        upper, lower = episode.gaps[k]
        if lower - upper <= ph.GAP_HEIGHT:
            continue  # a single opening
        t = int(np.ceil((ph.FIRST_PIPE_X + k * ph.PIPE_SPACING - ph.BIRD_X) / ph.PIPE_SPEED))
        y = episode.bird_y[min(t, episode.length)]
        taken[k] = "upper" if abs(y - upper) <= abs(y - lower) else "lower"
    return taken


def digest(targets: list[float]) -> str:
    """A short hash of the targets as written: a file whose targets were changed by hand or by a bad copy
    no longer matches it (the replay then checks that the flight is one the env flies)."""
    return hashlib.sha256(json.dumps(targets).encode()).hexdigest()[:16]


def choices(episode: Episode) -> np.ndarray:
    """``(T,)`` int8: at each step, the opening the pilot went on to fly through at the pipe ahead.

    ``0`` upper, ``1`` lower, ``-1`` where the pipe ahead has one opening or was not
    passed: the expert's ``commitment`` read off the flight, so that the plots of the
    expert's branches (notebook 06) split a class's flights the same way.
    """
    taken = gaps_taken(episode)
    ahead = ph.next_pipe_index(np.arange(episode.length))  # (T,) the pipe ahead at each step
    sides = np.full(episode.length, -1, dtype=np.int8)
    for k, side in taken.items():
        sides[ahead == k] = 0 if side == "upper" else 1
    return sides


def flight_path(path: Path | str) -> Path:
    """``path`` with the ``.flight`` suffix added when it has another or none."""
    path = Path(path)
    return path if path.suffix == SUFFIX else path.with_name(path.name + SUFFIX)


def _pilot(pilot: object) -> str:
    if pilot is None:
        return "anonymous"
    if not isinstance(pilot, str) or not PILOT_NAME.fullmatch(pilot):
        raise ValueError(f"pilot must be a name of 1-40 letters, digits, '-' or '_', got {pilot!r}")
    return pilot


def save(path: Path | str, *, difficulty: str, seed: int, targets: object, pilot: str | None = None,
         overwrite: bool = False) -> Path:
    """Write one finished flight to ``path`` (``.flight`` added if missing), whole or not at all.

    The targets are replayed first: a flight must end in a crash or at 1000 steps,
    on its last target. The file is written atomically (:func:`flappy.files.write_bytes`),
    and an existing file is never replaced unless ``overwrite`` is set (it is somebody's flight).

    Args:
        path: the file. difficulty: ``"easy"`` or ``"hard"``. seed: the episode's seed.
        targets: ``(T,)`` the target of every step, real numbers in [0, 1].
        pilot: the pilot's name (letters, digits, ``-``, ``_``).

    Returns:
        the path written.
    """
    path = flight_path(path)
    difficulty = ph.check_difficulty(difficulty)
    seed = arguments.seed("seed", seed)
    pilot = _pilot(pilot)
    targets = arguments.actions("targets", targets)
    if targets.ndim != 1 or len(targets) == 0:
        raise ValueError(f"targets must be one flight's targets, shape (T,) with T >= 1, got shape {targets.shape}")
    if np.any((targets < 0) | (targets > 1)):
        raise ValueError("targets must lie in [0, 1] (0 is the top of the screen); the env would clamp them, "
                         "so a flight file holds only targets it flies as written")
    episode = replay(difficulty, seed, targets)
    if episode.crash_cause is None and episode.length < MAX_STEPS:
        raise ValueError(f"this flight has not ended: {episode.length} steps without a crash, and a flight ends "
                         f"in a crash or at {MAX_STEPS} steps; fly it to its end before saving")
    if path.exists() and not overwrite:
        raise FileExistsError(f"{path}: a flight is saved there already; choose another name "
                              "(or pass overwrite=True to replace it)")
    listed = [float(x) for x in targets]
    record = {"flappy_flight": FORMAT, "physics": physics_fingerprint(), "difficulty": difficulty, "seed": seed,
              "pilot": pilot, "length": episode.length, "end": episode.crash_cause or CAP,
              "digest": digest(listed), "targets": listed}
    files.write_text(path, json.dumps(record, separators=(",", ":")) + "\n")
    return path


def load(path: Path | str) -> Flight:
    """Read a flight file and replay it in the env: the :class:`Flight`, or a :class:`FlightError` naming the file.

    Refused: a file that is not a flight's JSON, one of another format or physics,
    one whose targets do not end the episode where the file says (edited or cut
    short), or whose end differs from the replay's.
    """
    path = Path(path)
    try:
        record = json.loads(path.read_text(encoding="utf-8"))
    except OSError as error:
        raise FlightError(f"{path}: cannot read it ({error.strerror})") from None
    except (UnicodeDecodeError, json.JSONDecodeError):
        raise FlightError(f"{path}: not a flight file (not JSON text); flights are written by fb.flights.save") \
            from None
    if not isinstance(record, dict) or record.get("flappy_flight") != FORMAT:
        raise FlightError(f"{path}: not a flight file of format {FORMAT} (no \"flappy_flight\": {FORMAT} field)")
    if record.get("physics") != physics_fingerprint():
        raise FlightError(f"{path}: flown under other physics (another version of flappy): "
                          "it would not replay in this env")
    try:
        difficulty = ph.check_difficulty(record.get("difficulty"))
        seed = arguments.seed("seed", record.get("seed"))
        pilot = _pilot(record.get("pilot"))
        targets = arguments.actions("targets", record.get("targets"))
        if targets.ndim != 1 or len(targets) == 0 or np.any((targets < 0) | (targets > 1)):
            raise ValueError("targets must be a non-empty list of numbers in [0, 1]")
        if record.get("digest") != digest([float(x) for x in targets]):
            raise ValueError("its targets do not match the digest written with them (edited, or damaged)")
        episode = replay(difficulty, seed, targets)
    except ValueError as error:
        raise FlightError(f"{path}: {error}") from None
    end = episode.crash_cause or (CAP if episode.length == MAX_STEPS else None)
    if end is None:
        raise FlightError(f"{path}: its {episode.length} targets end the file before the flight ended "
                          "(cut short?): no crash and not at the cap")
    if (record.get("length"), record.get("end")) != (episode.length, end):
        raise FlightError(f"{path}: the file says {record.get('length')} steps ending {record.get('end')!r}, but its "
                          f"targets replay to {episode.length} steps ending {end!r} (edited?)")
    episode.commitment = choices(episode)
    return Flight(difficulty, seed, pilot, targets, episode, path)
