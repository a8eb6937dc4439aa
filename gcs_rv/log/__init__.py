"""Run logs: the MCAP recorder, reader, `log check`, replay (TUI and --rerun) and report.

Why this exists: every station run goes to one MCAP file that Foxglove opens as it is (JSON
with a schema per channel), that `gcs-rv replay` steps through or reruns against the core,
and that `gcs-rv report` turns into the paper's figures. The station only sees the
`RunRecorder` protocol (gcs_rv.station.recording); this package implements it. Import
`gcs_rv.log.cli` for the commands; matplotlib and Textual load only when a command needs them.
"""

from gcs_rv.log.config import run_attachments, run_metadata
from gcs_rv.log.recorder import Recorder, RecorderHealth, open_recorder

__all__ = ["Recorder", "RecorderHealth", "open_recorder", "run_attachments", "run_metadata"]
