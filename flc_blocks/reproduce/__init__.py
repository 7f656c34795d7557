"""The paper's study, rerun: its figures, metrics, Table 1 and claims.

`reproduce` (`pipeline`) runs everything and writes one folder; every
study is data (a `runner.Part`, one module each) run by one runner
(docs/reproduction.md).  The settings are a `Study` (`study`), the paper's
claims `claims`, REPORT.md `summary`.
"""

import importlib

#: Public name -> the module that defines it, imported on first use (the
#: command line checks its arguments without numpy).
_WHERE = {
    "Study": "study", "PAPER_PARAMETERS": "study", "PAPER_TABLE1": "study",
    "STEP": "study", "LABEL": "study", "INPUT_HOLDS": "study",
    "THEORY_ALPHA": "study", "D2_BOUND": "study", "build_loop": "study",
    "LEARNER_ALPHAS": "study", "Progress": "progress",
    "scenario": "simulation", "interval": "simulation",
    "Case": "runner", "Part": "runner", "run_cases": "runner",
    "run_part": "runner", "run_controllers": "runner",
    "segment_metrics": "segments", "signal_extremes": "segments",
    "segment_mask": "segments", "noise_study": "table1",
    "learner_study": "learner", "plant_study": "plants",
    "sldo_loop": "derivatives",
    "CLAIMS": "claims", "Evidence": "claims", "evidence": "claims",
    "judge": "claims", "FIGURES": "figures", "draw_figures": "figures",
    "markdown_table": "report", "write_csv": "report", "PARTS": "pipeline",
    "check_out": "folder", "output_files": "pipeline",
    "planned_runs": "pipeline", "reproduce": "pipeline"}

__all__ = list(_WHERE) + ["OUTPUT_FILES"]


def __getattr__(name):
    if name == "OUTPUT_FILES":          # the files reproduce writes
        value = __getattr__("output_files")()
    elif name in _WHERE:
        value = getattr(importlib.import_module(f".{_WHERE[name]}",
                                                __name__), name)
    else:
        raise AttributeError(f"module {__name__!r} has no attribute "
                             f"{name!r}")
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
