"""What a replay found, and its report."""

from __future__ import annotations

import collections
import dataclasses
from pathlib import Path
from typing import Any

from pcpg_msgs_py import BagMessage

from .diff import Divergence

__all__ = ["ReplayResult"]


@dataclasses.dataclass
class ReplayResult:
    """What a replay found; ``exit_code`` 0 (match or nothing to diff) or 1 (divergence)."""

    bag: Path
    mode: str  #: 'open loop (predictor,corrector)', 'closed loop', ...
    ticks: list[int]  #: the bag's tick stamps [ns]
    outputs: list[BagMessage]  #: what the replay produced
    compared: dict[str, int]  #: reference messages compared, per topic
    divergences: list[Divergence]
    notes: list[str]
    parameters: dict[str, Any]
    out: Path | None = None  #: where the replayed outputs were written (``--out``)
    merge_runs: tuple[Any, Any] | None = None  #: a merge episode's (study, nodes) runs

    @property
    def status(self) -> str:
        if self.divergences:
            return "diverged"
        return "match" if sum(self.compared.values()) else "nothing to diff"

    @property
    def exit_code(self) -> int:
        return 1 if self.divergences else 0

    @property
    def first(self) -> Divergence | None:
        return self.divergences[0] if self.divergences else None

    def report(self, *, limit: int = 8) -> str:
        """The divergence report: first divergent tick and field, expected and got."""
        lines = [f"replay {self.bag} ({self.mode}): {len(self.ticks)} ticks, "
                 f"{len(self.outputs)} messages produced; {self.status.upper()}"]
        lines += [f"  note: {n}" for n in self.notes]
        if sum(self.compared.values()):
            lines.append("  compared: " + ", ".join(f"{t} {n}" for t, n in
                                                    sorted(self.compared.items())))
        else:
            where = (f"written to {self.out}" if self.out is not None
                     else "write them with --out")
            lines.append("  nothing to diff: the bag records no output of the replayed "
                         f"nodes ({where}).")
        if self.divergences:
            lines.append(f"  FIRST DIVERGENCE at {self.divergences[0].describe()}")
            per: dict[str, list[Divergence]] = collections.defaultdict(list)
            for d in self.divergences:
                per[d.topic].append(d)
            for topic, items in sorted(per.items(), key=lambda kv: kv[1][0].stamp):
                ticks = sorted({d.tick for d in items})
                lines.append(f"  {topic}: {len(items)} field(s) differ over {len(ticks)} "
                             f"tick(s), from tick {ticks[0]}")
            lines.append(f"  first {min(limit, len(self.divergences))} of "
                         f"{len(self.divergences)}:")
            lines += [f"    {d.describe()}" for d in self.divergences[:limit]]
        return "\n".join(lines)

