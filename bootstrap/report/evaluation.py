"""The out-of-sample evaluation of a run (`bootstrap evaluate`) as a table and summary lines."""

from __future__ import annotations

from bootstrap.cycle.evaluation import ROW_KEYS, Evaluation
from bootstrap.cycle.records import SOFT_SOFTNESS_M
from bootstrap.report.table import format_table

SUMMARY_LABELS = {
    "a_pred_median_rel": "sequential prediction, median |a_pred - a| / a, soft objects",
    "a_loo_median_rel": "leave-one-object-out, median |a_loo - a| / a, soft objects",
    "a_re_median_rel": "in-sample re-estimate, median |a_re - a| / a, soft objects",
    "a_pred_median_rel_all": "sequential prediction, median |a_pred - a| / a, all objects",
    "a_loo_median_rel_all": "leave-one-object-out, median |a_loo - a| / a, all objects",
    "a_re_median_rel_all": "in-sample re-estimate, median |a_re - a| / a, all objects",
    "d_loo_median_abs": "leave-one-object-out, median |d_loo - d|, all objects",
}


SUMMARY_OVER = {
    "a_pred_median_rel": ("a_pred", True),
    "a_loo_median_rel": ("a_loo", True),
    "a_re_median_rel": ("a_re", True),
    "a_pred_median_rel_all": ("a_pred", False),
    "a_loo_median_rel_all": ("a_loo", False),
    "a_re_median_rel_all": ("a_re", False),
    "d_loo_median_abs": ("d_loo", False),
}
"""Per summary figure: the prediction whose rows it is the median over, and whether only soft objects count."""


def summary_counts(evaluation: Evaluation) -> dict[str, int]:
    """How many objects each summary median is over: the rows with its prediction (and a measured d for d_loo), soft ones where it says so."""
    counts = {}
    for key, (prediction, soft_only) in SUMMARY_OVER.items():
        counts[key] = sum(
            1 for row, s in zip(evaluation.rows, evaluation.softness_m)
            if getattr(row, prediction) is not None and (prediction != "d_loo" or row.d is not None)
            and (s >= SOFT_SOFTNESS_M or not soft_only)
        )
    return counts


def evaluation_text(evaluation: Evaluation) -> str:
    """The rows as a Markdown table (keys `ROW_KEYS`), then one line per summary figure with the objects it is over."""
    table = format_table([row.to_dict() for row in evaluation.rows], ROW_KEYS, "markdown")
    summary = evaluation.summary.to_dict()
    counts = summary_counts(evaluation)
    lines = []
    for key, value in summary.items():
        n = counts[key]
        shown = "n/a" if value is None else f"{value:.3f} ({n} object{'' if n == 1 else 's'})"
        lines.append(f"{SUMMARY_LABELS[key]}: {shown}")
    return f"features: {evaluation.features}\n\n{table}\n\n" + "\n".join(lines)
