"""Table 1: MSE of the SLDO's estimate under noise, type-1 against type-2.

The noise of `flc_blocks.reproduce.simulation` (docs/deviations.md,
"Measurement noise"), scaled for each learner by its own noise-free run;
MSE of dhat against d over the run; mean over ``study.seeds`` seeds and its
95 % Student-t interval; the improvement of type 2 paired over seeds.
"""

from functools import partial

from .report import ci_text, configuration, table
from .runner import Case, Part, find, improvement, mse_dhat, run_part, \
    spread
from .simulation import sigma
from .study import PAPER_TABLE1

__all__ = ["PART", "NAME", "noise_study", "table1_markdown", "mse_dhat"]

NAME = "table1"
_TAGS = ((False, "type1"), (True, "type2"))


def cases(study):
    """Each learner's FLC-SLDO with noise inputs: noise-free, then
    ``study.seeds`` seeds at each SNR."""
    return [Case({"learner": tag}, partial(study.loop, "flc-sldo",
                                           noise=True, type2=type2),
                 snr=study.snr, seeds=study.seeds, measure=mse_dhat(study),
                 stage=f"Table 1, type-{1 + type2} learner")
            for type2, tag in _TAGS]


def rows(study, results):
    """One row per SNR: each learner's sigma on x1, x2, noise-free MSE,
    mean MSE and interval, diverged runs; the paired improvement; the
    paper's numbers."""
    out = []
    for snr in study.snr:
        row = {"snr_db": snr, "seeds": study.seeds}
        values = {}
        for _, tag in _TAGS:
            res = find(results, learner=tag)
            values[tag] = res.noisy.get(snr, [None] * study.seeds)
            s1, s2 = sigma(res.power, snr) if res.power else (None, None)
            row |= {f"{tag}_sigma_x1": s1, f"{tag}_sigma_x2": s2,
                    f"{tag}_mse_noise_free": res.free} | \
                spread(f"{tag}_mse", values[tag], diverged=f"{tag}_diverged")
        row |= improvement(values["type1"], values["type2"],
                           row["type1_mse_mean"])
        p1, p2, pct = PAPER_TABLE1.get(float(snr), (None,) * 3)
        row |= {"paper_type1": p1, "paper_type2": p2,
                "paper_improvement_pct": pct,
                "paper_improvement_from_its_table": None if p1 is None
                else 100 * (p1 - p2) / p1}
        out.append(row)
    return out


def noise_study(study, progress=None):
    """Table 1's rows (`rows`) for a study's settings."""
    return run_part(PART, study, progress)


def table1_markdown(rows):
    """Table 1's rows as the Markdown table of table1.md and REPORT.md."""
    return table(rows, [
        ("SNR (dB)", "snr_db"),
        ("type-1 MSE (95 % CI)", lambda r: ci_text(r, "type1_mse")),
        ("type-2 MSE (95 % CI)", lambda r: ci_text(r, "type2_mse")),
        ("diverged (t1/t2)", lambda r: f"{r['type1_diverged']}/"
         f"{r['type2_diverged']} of {r['seeds']}"),
        ("ours: improvement % (95 % CI)",
         lambda r: ci_text(r, "improvement", 3, mean="improvement_pct")),
        ("paper type-1", "paper_type1"), ("paper type-2", "paper_type2"),
        ("paper: improvement %", "paper_improvement_pct")])


def markdown(rows, study):
    """The file table1.md."""
    return ("# Table 1: MSE of the SLDO's disturbance estimate\n\n"
            + configuration(study) + "  Type 1: the same SLDO with the "
            "type-1 learner.\n\n" + table1_markdown(rows))


PART = Part(NAME, cases, rows, markdown)
