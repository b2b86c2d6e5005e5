"""What a report shows of one run, from library calls only: the log, its score and its replay."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .errors import ReportError

if TYPE_CHECKING:
    from uuvlab.logs.model import MissionLog, TargetSchedule
    from uuvlab.logs.topicmap import TopicMap
    from uuvlab.metrics.score import RunScore, ScoreSettings
    from uuvlab.replay.result import ReplayResult


@dataclass(frozen=True, eq=False)
class RunContent:
    """One run of a report: its name (the file or folder name, never its path) and results."""

    name: str
    log: MissionLog
    score: RunScore
    replay: ReplayResult | None
    #: why the log could not be replayed (None when it was): e.g. an ArduSub log has no sonar
    replay_problem: str | None = None

    @property
    def verdict(self) -> str:
        """The replay's verdict, or ``NOT REPLAYED`` for a log that could not be replayed."""
        return "NOT REPLAYED" if self.replay is None else self.replay.verdict

    @property
    def config(self) -> dict[str, Any] | None:
        """The controller config the replay used, else the log's recorded one (None: neither)."""
        if self.replay is not None:
            return self.replay.config.to_dict()
        recorded = self.log.controller_config()
        return None if recorded is None else recorded.to_dict()

    @property
    def settings(self) -> ScoreSettings:
        """The scoring settings the run was scored with (those of ``uuvlab score``)."""
        return self.score.settings


def gather(
    path: str | Path,
    settings: ScoreSettings | None = None,
    *,
    name: str | None = None,
    topic_map: TopicMap | None = None,
    target: TargetSchedule | None = None,
) -> RunContent:
    """Open (with ``topic_map``, when given), score and replay the log at ``path``.

    ``name`` is what the report calls the run (default: the file or folder name;
    the dashboard passes an upload's own name, not its name in the library). As
    ``uuvlab score`` does, the folder's campaign.toml may name the topic map and the
    target; ``target`` is used for a log that records none and has none there.

    ``settings`` default to what ``uuvlab score PATH`` would use (a ``campaign.toml``
    beside the log included). The replay's re-run plans feed the score, so the log is
    replayed once; a log that cannot be replayed (no sonar, say) is still reported, with
    the reason. A folder of several logs is a ``ReportError``; raises the log layer's
    ``LogError`` or ``MetricsError`` (no heading or target to score), each naming the file.
    """
    from uuvlab.campaign.plan import plan_campaign
    from uuvlab.logs.open import open_log
    from uuvlab.logs.topicmap import parse_map
    from uuvlab.metrics.score import score_run
    from uuvlab.replay.api import replay
    from uuvlab.replay.errors import ReplayError

    tasks = plan_campaign([str(path)], target=target)
    if len(tasks) != 1:
        raise ReportError(path, f"holds {len(tasks)} logs; a report is about one log (name it, or use --compare)")
    p = Path(tasks[0].path)  # a ROS 2 bag's storage file names its folder, the run
    task = tasks[0]
    if topic_map is None and task.topic_map is not None:
        topic_map = parse_map(task.topic_map.text, task.topic_map.where)
    log = open_log(p, topic_map)
    if task.target is not None and log.target.empty:
        log = log.with_target(task.target)  # a heading-only log scored against the target given
    result: ReplayResult | None = None
    problem: str | None = None
    try:
        result = replay(log)
    except ReplayError as err:
        problem = " ".join(str(err).split())
    rerun_plan = None if result is None else result.plan
    score = score_run(log, settings=settings or task.settings, rerun_plan=rerun_plan)
    return RunContent(name=name or p.name, log=log, score=score, replay=result, replay_problem=problem)
