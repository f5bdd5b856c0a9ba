"""The training logs of a run (``progress.csv``, TensorBoard under ``tb/``), continued across a resume.

SB3's logger starts ``progress.csv`` afresh and TensorBoard writes a new event file per start. A
run resumed from its checkpoint at step ``k`` instead keeps one history: the rows logged after
``k`` by the killed attempt are dropped from ``progress.csv`` and new rows appended; TensorBoard
hides the killed attempt's events from step ``k`` on (``SummaryWriter(purge_step=k)``).
"""

from __future__ import annotations

import csv
import io
import os
import sys
from pathlib import Path

from stable_baselines3.common.logger import CSVOutputFormat, HumanOutputFormat, KVWriter, Logger, TensorBoardOutputFormat

from propgc_env.atomic import write_text
from agents.runs import PROGRESS, TENSORBOARD

STEP_COLUMN = "time/total_timesteps"
"""The column of progress.csv that holds the step count of each row."""


class _AppendingCSV(CSVOutputFormat):
    """SB3's CSV writer, continuing an existing file (its header and rows) instead of truncating it."""

    def __init__(self, filename: Path):
        if not filename.is_file() or filename.stat().st_size == 0:
            super().__init__(str(filename))
            return
        self.file = open(filename, "r+")  # SB3 rewrites the header in place when new keys appear
        self.keys = next(csv.reader([self.file.readline()]), [])
        self.file.seek(0, os.SEEK_END)
        self.separator = ","
        self.quotechar = '"'


class _TensorBoard(TensorBoardOutputFormat):
    """SB3's TensorBoard writer with ``purge_step``: events of a killed attempt from that step on are hidden."""

    def __init__(self, folder: Path, purge_step: int | None):
        from torch.utils.tensorboard import SummaryWriter

        self.writer = SummaryWriter(log_dir=str(folder), purge_step=purge_step)
        self._is_closed = False


def drop_rows_after(path: Path, step: int) -> None:
    """Rewrite ``progress.csv`` (atomically) without the rows logged after ``step``."""
    if not path.is_file():
        return
    rows = list(csv.reader(io.StringIO(path.read_text())))
    if not rows or STEP_COLUMN not in rows[0]:
        return
    col = rows[0].index(STEP_COLUMN)
    kept = [rows[0]] + [r for r in rows[1:] if col < len(r) and r[col] and float(r[col]) <= step]
    out = io.StringIO()
    csv.writer(out, lineterminator="\n").writerows(kept)
    write_text(path, out.getvalue())


def make_logger(run_dir: Path, stdout: bool, tensorboard: bool, resume_step: int | None = None) -> Logger:
    """SB3 logger writing ``progress.csv`` (continued from ``resume_step`` when given), TensorBoard
    events in ``tb/`` (with ``tensorboard``) and, with ``stdout``, SB3's table on stdout."""
    formats: list[KVWriter] = [HumanOutputFormat(sys.stdout)] if stdout else []
    if resume_step is not None:
        drop_rows_after(run_dir / PROGRESS, resume_step)
    formats.append(_AppendingCSV(run_dir / PROGRESS))
    if tensorboard:
        formats.append(_TensorBoard(run_dir / TENSORBOARD, resume_step))
    return Logger(str(run_dir), formats)
