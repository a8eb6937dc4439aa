"""`gcs-rv report FILE --out DIR`: the paper's figures and the summary table of one run.

Why this exists: the glue between the log and the figures -- one pass over the file
(gcs_rv.log.reader, the topics the report reads only), folded into `ReportData`, then each
figure of gcs_rv.log.figures, `summary.md` and `summary.json` written to DIR.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

from gcs_rv.log import topics
from gcs_rv.log.figures import FIGURES
from gcs_rv.log.reader import LogReader, LogState, Progress
from gcs_rv.log.report_data import TOPICS, ReportData
from gcs_rv.log.summary import markdown, summary


@dataclass(frozen=True, slots=True)
class Report:
    figures: list[Path]
    summary_md: Path
    summary: dict[str, Any]
    state: LogState


def load(
    source: str | Path | IO[bytes], progress: Progress | None = None
) -> tuple[ReportData, LogState]:
    data = ReportData()
    with LogReader(source, progress) as reader:
        for msg in reader.messages(set(TOPICS)):
            data.add(msg.topic, msg.t_s, msg.json())
        return data, reader.state


def write_report(source: str | Path, out_dir: Path, progress: Progress | None = None) -> Report:
    data, state = load(source, progress)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, draw in FIGURES.items():
        draw(data, out_dir / name)
        paths.append(out_dir / name)
    result = summary(data, state.metadata.get(topics.METADATA_NAME, {}))
    (out_dir / "summary.json").write_text(json.dumps(result, indent=2) + "\n")
    md = out_dir / "summary.md"
    md.write_text(markdown(result, list(FIGURES), Path(source).name))
    return Report(paths, md, result, state)
