"""The out-of-sample evaluation of a run (`bootstrap evaluate`) as a table and summary lines."""

from __future__ import annotations

from bootstrap.cycle.evaluation import ROW_KEYS, Evaluation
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


def evaluation_text(evaluation: Evaluation) -> str:
    """The rows as a Markdown table (keys `ROW_KEYS`), then one line per summary figure."""
    table = format_table([row.to_dict() for row in evaluation.rows], ROW_KEYS, "markdown")
    summary = evaluation.summary.to_dict()
    lines = [
        f"{SUMMARY_LABELS[key]}: {'n/a' if value is None else f'{value:.3f}'}" for key, value in summary.items()
    ]
    return f"features: {evaluation.features}\n\n{table}\n\n" + "\n".join(lines)
