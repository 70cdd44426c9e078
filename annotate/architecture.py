"""The paper's architecture test (Sect. 5, Table 5): simulated users fetch objects by talking.

Each simulated user (:class:`annotate.users.UserProfile`) holds ``dialogues`` dialogues,
each in a new random scene (``sim.random_scene``; the scene of dialogue ``j`` of user
``u`` is drawn from ``random.Random("kejia.architecture/<seed>/<u>/<j>")``). In a
dialogue:

1. the robot sees the scene through a **KB source** (:data:`KB_SOURCES`): ``perception``
   (the simulated KeJia's first frame through ``pipeline.perception``, perceived objects
   paired with the scene's by mask IoU, :func:`annotate.perception_scenes.perceive_scene`)
   or ``ground-truth`` (the scene's own KB);
2. the user wants one object (drawn among those the user can single out with some
   description); what the user can say is the WEG generator's sentences on the scene's
   ground-truth KB in the user's style, each with the grounding the user means;
3. each sentence goes through the user's speech recogniser (:func:`annotate.users.hear`)
   and then the real dialogue manager (:class:`pipeline.dialogue.DialogueManager`, the
   ``kejia chat`` path, with the recogniser's confidence); the user answers the robot from
   the intent: after "which one?" a further constraint that best narrows what the user
   believes is still open, "yes"/"no" to "Do you want the X?", the category a synonym
   stands for when asked about a word ("a drink"), the same sentence again when asked to
   repeat or asked about a word the user never said (a mishearing), another sentence
   after "nothing matches" or "please rephrase";
4. once the robot confirms an object, the planner (``pipeline.planning``, goal ``give``)
   plans on the robot's KB; the plan's objects are mapped to the scene's and executed in
   the simulator (:func:`sim.execute_plan`). The dialogue (a *group*) is **correct** when
   the object handed over is the one the user meant. A dialogue with no confirmed object
   after ``max_turns`` turns, a plan that fails, or a plan step on an object that is not
   in the scene is not.

A *query* is a user sentence with content (not a yes/no answer, not a word answer); it
is **correct** when the robot's grounding of what it heard (its best complete parse,
grounded in its KB and mapped to the scene's objects) is exactly the grounding the user
meant. A query heard with a confidence below ``min_confidence`` is not grounded, so it is
not correct. Everything is seeded; the result holds no timings.
"""

from __future__ import annotations

import random
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from annotate.dataset import Example
from annotate.errors import AnnotateError
from annotate.generate import generate_scene_examples
from annotate.users import DEFAULT_USERS, UserProfile, hear, synonym_category
from pipeline.dialogue import DialogueManager, ReplyTemplates, RobotAct
from pipeline.errors import PipelineError
from pipeline.grounding import Grounder
from pipeline.kb import KnowledgeBase
from pipeline.language import SemanticParser, SentenceTooLongError
from pipeline.planning import Goal, PlannerConfig, PlanningError, make_planner
from replay.scenes import scene_kb
from sim import SceneSpec, SimError, execute_plan, random_scene

__all__ = [
    "KB_SOURCES",
    "ArchitectureConfig",
    "ArchitectureError",
    "ArchitectureResult",
    "DialogueResult",
    "Fetch",
    "RobotView",
    "TurnRecord",
    "UserResult",
    "execute_fetch",
    "run_architecture",
    "run_dialogue",
    "run_user",
]


class ArchitectureError(AnnotateError):
    """The architecture test was misconfigured (names the field, the value and the limit)."""


@dataclass(frozen=True, slots=True)
class RobotView:
    """What the robot knows of a scene: its KB and, for each of its object ids, the scene
    object it is (perceived objects paired with none are absent)."""

    kb: KnowledgeBase
    to_scene: Mapping[int, int]


KBSource = Callable[[SceneSpec, object], RobotView]
"""A scene (and an object library, or None for the shipped one) to the robot's view."""


def _ground_truth_view(scene: SceneSpec, _library: object) -> RobotView:
    kb = scene_kb(scene)
    return RobotView(kb, MappingProxyType({i: i for i in kb.ids}))


def _perception_view(scene: SceneSpec, library: object) -> RobotView:
    from annotate.perception_scenes import perceive_scene

    seen = perceive_scene(scene, library)
    return RobotView(seen.frame.kb, seen.to_gt)


KB_SOURCES: Mapping[str, KBSource] = MappingProxyType({
    "perception": _perception_view,
    "ground-truth": _ground_truth_view,
})
"""Where the robot's KB comes from in the architecture test."""


@dataclass(frozen=True, slots=True)
class ArchitectureConfig:
    """The architecture test: ``dialogues`` dialogues per user, scenes of
    ``min_objects``..``max_objects`` objects, at most ``max_turns`` user turns per
    dialogue; the manager asks to repeat below ``min_confidence`` (recogniser confidence,
    0-1) and names the candidates when at most ``list_up_to`` (0: never, as in the paper);
    ``descriptions_per_object`` / ``paraphrases`` size what a user can say (the WEG
    generator's options); the planner by registry name, with ``plan_time_limit_s``."""

    users: tuple[UserProfile, ...] = DEFAULT_USERS
    dialogues: int = 10
    seed: int = 0
    min_objects: int = 6
    max_objects: int = 10
    max_turns: int = 8
    min_confidence: float = 0.5
    list_up_to: int = 0
    kb_source: str = "perception"
    planner: str = "asp"
    plan_time_limit_s: float = 60.0
    descriptions_per_object: int = 4
    paraphrases: int = 2

    def __post_init__(self) -> None:
        if self.dialogues < 0 or self.max_turns < 1 or self.seed < 0:
            raise ArchitectureError(f"need dialogues >= 0, max_turns >= 1 and seed >= 0, got "
                                    f"{self.dialogues}, {self.max_turns} and {self.seed}")
        if not 1 <= self.min_objects <= self.max_objects:
            raise ArchitectureError(f"need 1 <= min_objects <= max_objects, got "
                                    f"{self.min_objects} and {self.max_objects}")
        if not 0.0 <= self.min_confidence <= 1.0:
            raise ArchitectureError(f"min_confidence must be in [0, 1], got "
                                    f"{self.min_confidence}")
        if self.kb_source not in KB_SOURCES:
            raise ArchitectureError(f"unknown KB source {self.kb_source!r} (known: "
                                    f"{', '.join(KB_SOURCES)})")


@dataclass(frozen=True, slots=True)
class TurnRecord:
    """One user turn: what the user meant to say, what was heard (and its confidence),
    the robot's reply and act; for a query, the grounding meant and whether the robot's
    grounding of the heard sentence equals it."""

    said: str
    heard: str
    confidence: float
    reply: str
    act: str
    query: bool
    meant: tuple[int, ...] = ()
    correct: bool = False

    def to_json_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"said": self.said, "heard": self.heard,
                               "confidence": round(self.confidence, 3), "reply": self.reply,
                               "act": self.act, "query": self.query}
        if self.query:
            out["meant"] = list(self.meant)
            out["correct"] = self.correct
        return out


@dataclass(frozen=True, slots=True)
class DialogueResult:
    """One dialogue: the scene, the object the user meant, the turns, what the robot
    confirmed and handed over (scene ids), whether it is correct, and why not."""

    user: str
    index: int
    scene: str
    objects: int
    target: int
    target_name: str
    turns: tuple[TurnRecord, ...]
    confirmed: int | None
    handed: int | None
    plan: str | None
    correct: bool
    reason: str = ""

    @property
    def queries(self) -> int:
        return sum(1 for t in self.turns if t.query)

    @property
    def correct_queries(self) -> int:
        return sum(1 for t in self.turns if t.query and t.correct)

    def to_json_dict(self) -> dict[str, Any]:
        return {"user": self.user, "dialogue": self.index, "scene": self.scene,
                "objects": self.objects, "target": self.target,
                "target_name": self.target_name, "confirmed": self.confirmed,
                "handed": self.handed, "plan": self.plan, "correct": self.correct,
                "reason": self.reason, "turns": [t.to_json_dict() for t in self.turns]}


@dataclass(frozen=True, slots=True)
class UserResult:
    """A user's dialogues and the Table 5 figures: groups, correct groups, queries."""

    name: str
    style: str
    dialogues: tuple[DialogueResult, ...]

    @property
    def total_groups(self) -> int:
        return len(self.dialogues)

    @property
    def correct_groups(self) -> int:
        return sum(d.correct for d in self.dialogues)

    @property
    def total_queries(self) -> int:
        return sum(d.queries for d in self.dialogues)

    @property
    def correct_queries(self) -> int:
        return sum(d.correct_queries for d in self.dialogues)


@dataclass(frozen=True, slots=True)
class ArchitectureResult:
    """Every user's result; :attr:`group_rate` is the paper's "average 0.83"."""

    users: tuple[UserResult, ...] = field(default_factory=tuple)
    kb_source: str = "perception"

    @property
    def total_groups(self) -> int:
        return sum(u.total_groups for u in self.users)

    @property
    def correct_groups(self) -> int:
        return sum(u.correct_groups for u in self.users)

    @property
    def group_rate(self) -> float:
        return self.correct_groups / self.total_groups if self.total_groups else 0.0

    @property
    def query_rate(self) -> float:
        """The mean over users of correct/total queries."""
        rates = [u.correct_queries / u.total_queries for u in self.users if u.total_queries]
        return sum(rates) / len(rates) if rates else 0.0


def run_architecture(config: ArchitectureConfig | None = None,
                     parser: SemanticParser | None = None, library: object = None,
                     tick: Callable[[int], None] | None = None) -> ArchitectureResult:
    """Every user's ``config.dialogues`` dialogues (see the module docstring)."""
    cfg = config or ArchitectureConfig()
    base = parser or SemanticParser.default()
    users = tuple(run_user(cfg, u, base, library, tick) for u in range(len(cfg.users)))
    return ArchitectureResult(users, cfg.kb_source)


def run_user(config: ArchitectureConfig, u: int, parser: SemanticParser,
             library: object = None, tick: Callable[[int], None] | None = None) -> UserResult:
    """The dialogues of user ``u`` (``config.users[u]``); independent of the other users."""
    profile = config.users[u]
    dialogues = []
    for j in range(config.dialogues):
        dialogues.append(run_dialogue(config, profile, u, j, parser, library))
        if tick is not None:
            tick(1)
    return UserResult(profile.name, profile.style, tuple(dialogues))


# ---------------------------------------------------------------------- one dialogue
@dataclass(slots=True)
class _User:
    """The user's side of one dialogue: the sentences at hand and what is believed open."""

    profile: UserProfile
    pool: list[Example]
    target: int
    rng: random.Random
    used: set[str] = field(default_factory=set)
    belief: frozenset[int] | None = None

    def pick(self, families: Sequence[str], narrowing: bool) -> Example | None:
        """A sentence meaning a set with the target in it: of ``families`` if there is
        one; when narrowing, one that leaves the fewest of the believed-open objects."""
        fitting = [e for e in self.pool if self.target in e.grounding
                   and e.sentence not in self.used]
        preferred = [e for e in fitting if e.family in families] or fitting
        if not preferred:
            return None
        if narrowing and self.belief is not None:
            belief = self.belief

            def left(e: Example) -> int:
                return len(belief & set(e.grounding))

            least = min(left(e) for e in preferred)
            preferred = [e for e in preferred if left(e) == least]
        choice = self.rng.choice(preferred)
        self.used.add(choice.sentence)
        return choice


def _scene(cfg: ArchitectureConfig, u: int, j: int) -> tuple[SceneSpec, random.Random]:
    rng = random.Random(f"kejia.architecture/{cfg.seed}/{u}/{j}")
    n = rng.randint(cfg.min_objects, cfg.max_objects)
    name = f"arch-{cfg.seed}-u{u + 1}-d{j + 1:02d}"
    try:
        return random_scene(rng.randrange(2**31 - 1), n, name=name), rng
    except SimError as err:
        raise ArchitectureError(f"scene {name}: {err}") from err


def _words(text: str) -> list[str]:
    return [w.lower().strip(",.?!") for w in text.split()]


def run_dialogue(cfg: ArchitectureConfig, profile: UserProfile, u: int, j: int,
                 parser: SemanticParser, library: object = None) -> DialogueResult:
    """Dialogue ``j`` of user ``u`` (``profile``) under ``cfg``."""
    scene, rng = _scene(cfg, u, j)
    truth = scene_kb(scene)
    view = KB_SOURCES[cfg.kb_source](scene, library)
    pool = generate_scene_examples(truth, scene.name, rng.randrange(2**31 - 1),
                                   profile.generator_config(cfg.descriptions_per_object,
                                                            cfg.paraphrases))
    singled = sorted({i for e in pool if len(e.grounding) == 1 for i in e.grounding})
    target = rng.choice(singled or list(truth.ids))
    target_name = truth.object(target).name
    vocabulary = sorted({w for e in pool for w in _words(e.sentence) if w})
    user = _User(profile, pool, target, rng)
    manager = DialogueManager(parser, view.kb, ReplyTemplates(list_up_to=cfg.list_up_to),
                              min_confidence=cfg.min_confidence)
    grounder = Grounder(view.kb)
    turns: list[TurnRecord] = []
    intended = user.pick(profile.opening, narrowing=False)
    answer: str | None = None
    repeats = 0
    confirmed: int | None = None
    for _ in range(cfg.max_turns):
        if answer is None and intended is None:
            break
        said = answer if answer is not None else intended.sentence  # type: ignore[union-attr]
        heard = hear(said, profile.asr, vocabulary, rng)
        query = answer is None
        correct = False
        if query and heard.confidence >= cfg.min_confidence:
            correct = _grounds_right(manager, grounder, view, heard.text,
                                     intended.grounding)  # type: ignore[union-attr]
        reply = manager.turn(heard.text, heard.confidence)
        turns.append(TurnRecord(said, heard.text, heard.confidence, reply.text,
                                reply.act.value, query,
                                tuple(intended.grounding) if query and intended else (),
                                correct))
        if query and intended is not None and reply.act in (
                RobotAct.ASK, RobotAct.ANSWER, RobotAct.CHECK, RobotAct.CONFIRM):
            meant = frozenset(intended.grounding)
            narrowed = user.belief is not None and manager.state.is_open
            user.belief = (user.belief & meant) if narrowed and user.belief else meant
        answer = None
        if reply.act is RobotAct.CONFIRM and reply.goal is not None:
            confirmed = reply.goal.object_id
            break
        if reply.act in (RobotAct.ANSWER, RobotAct.CHECK) and len(reply.candidates) == 1:
            (only,) = reply.candidates
            answer = "yes" if view.kb.object(only).name == target_name else "no"
            continue
        if reply.act is RobotAct.ASK:
            if manager.state.candidates is None:  # "no" reset the dialogue: start again
                user.belief = None
                intended = user.pick(profile.opening, narrowing=False)
            else:
                intended = user.pick(profile.narrowing, narrowing=True)
            repeats = 0
            continue
        pending = manager.state.pending
        if reply.act is RobotAct.CLARIFY and pending is not None and intended is not None:
            said_words = _words(intended.sentence)
            category = synonym_category(pending.word)
            if pending.word in said_words and category is not None:
                answer = f"a {category.replace('_', ' ')}"
                continue
            if pending.word not in said_words and repeats < 2:  # misheard: say it again
                repeats += 1
                continue
        if reply.act is RobotAct.NOT_UNDERSTOOD and repeats < 1:
            repeats += 1
            continue
        repeats = 0
        intended = user.pick(profile.narrowing if manager.state.is_open else profile.opening,
                             narrowing=manager.state.is_open)
    return _finish(cfg, profile, j, scene, view, target, target_name, turns, confirmed)


def _grounds_right(manager: DialogueManager, grounder: Grounder, view: RobotView,
                   heard: str, meant: Sequence[int]) -> bool:
    """The robot's best complete parse of ``heard`` grounds to exactly ``meant``."""
    try:
        parse = manager.best_parse(heard)
    except SentenceTooLongError:
        return False
    if parse is None or not parse.complete:
        return False
    try:
        ids = grounder.ground(parse.lf)
    except PipelineError:
        return False
    return sorted(view.to_scene.get(i, -1 - i) for i in ids) == sorted(meant)


@dataclass(frozen=True, slots=True)
class Fetch:
    """What became of a confirmed object: the scene object the robot handed over (None:
    none), the plan (text form) and, when something failed, why."""

    handed: int | None
    plan: str | None
    failure: str = ""


def execute_fetch(scene: SceneSpec, view: RobotView, confirmed: int, planner_name: str = "asp",
                  time_limit_s: float = 60.0) -> Fetch:
    """Plan the hand-over of the robot's object ``confirmed`` on its KB (goal ``give``),
    map the plan's objects to the scene's and execute it in the simulator."""
    planner = make_planner(planner_name, PlannerConfig(time_limit_s=time_limit_s))
    try:
        plan = planner.plan(view.kb, confirmed, Goal.GIVE)
    except PlanningError as err:
        return Fetch(None, None, f"planning failed: {err}")
    unmapped = sorted({o for _, o in plan.actions if o not in view.to_scene})
    if unmapped:
        return Fetch(None, str(plan), f"the plan moves perceived object(s) {unmapped}, "
                                      "which are no object of the scene")
    try:
        run = execute_plan(scene, [(a, view.to_scene[o]) for a, o in plan.actions])
    except SimError as err:
        return Fetch(None, str(plan), f"execution failed: {err}")
    given = run.final.given
    return Fetch(given[-1].id if given else None, str(plan))


def _finish(cfg: ArchitectureConfig, profile: UserProfile, j: int, scene: SceneSpec,
            view: RobotView, target: int, target_name: str, turns: list[TurnRecord],
            confirmed: int | None) -> DialogueResult:
    def result(correct: bool, reason: str, scene_confirmed: int | None = None,
               fetch: Fetch | None = None) -> DialogueResult:
        return DialogueResult(profile.name, j + 1, scene.name, len(scene.objects), target,
                              target_name, tuple(turns), scene_confirmed,
                              fetch.handed if fetch else None, fetch.plan if fetch else None,
                              correct, reason)

    if confirmed is None:
        return result(False, f"no object confirmed in {len(turns)} turn"
                             f"{'s' if len(turns) != 1 else ''}")
    scene_confirmed = view.to_scene.get(confirmed)
    fetch = execute_fetch(scene, view, confirmed, cfg.planner, cfg.plan_time_limit_s)
    if fetch.failure:
        return result(False, fetch.failure, scene_confirmed, fetch)
    if fetch.handed != target:
        return result(False, f"handed over {fetch.handed}, the user meant {target}",
                      scene_confirmed, fetch)
    return result(True, "", scene_confirmed, fetch)
