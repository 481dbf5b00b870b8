"""The paper's experiments as one resumable study (Wang et al. 2024, Table 1 and Figures 5-7):
:func:`paper_grid` (what to run), :func:`run_study` (run it through :func:`snn.score`'s cache,
recording failures; :func:`run_studies` several grids in one pool), :func:`write_report` (Markdown + PNGs from whatever has finished)."""

from brain_topokit.study.grid import PAPER_ARCHITECTURES, PAPER_TASKS, Grid, Job, paper_grid, resolve, task_id
from brain_topokit.study.paper import TABLE1, PaperScore, paper_score
from brain_topokit.study.report import StudyResults, collect, table1, write_report
from brain_topokit.study.run import JobRecord, StudyRun, run_job, run_studies, run_study

__all__ = ["Grid", "Job", "paper_grid", "resolve", "task_id", "PAPER_ARCHITECTURES", "PAPER_TASKS", "TABLE1",
           "PaperScore", "paper_score", "run_study", "run_studies", "run_job", "JobRecord", "StudyRun", "collect", "table1",
           "StudyResults", "write_report"]
