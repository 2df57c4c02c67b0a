"""The results table (the paper's Table I and more) in Markdown, CSV, LaTeX or JSON."""

from __future__ import annotations

import json
from typing import Any, Sequence

import pandas as pd

from bootstrap.errors import BadInput

FORMATS = ("markdown", "csv", "latex", "json")


def format_table(rows: Sequence[dict[str, Any]], columns: Sequence[str], fmt: str) -> str:
    """Render rows with the given columns; json is a list of objects with exactly those keys."""
    if fmt not in FORMATS:
        raise BadInput(f"--format {fmt}: must be one of {', '.join(FORMATS)}")
    if fmt == "json":
        return json.dumps([{column: row.get(column) for column in columns} for row in rows])
    frame = pd.DataFrame([{column: row.get(column) for column in columns} for row in rows], columns=list(columns))
    if fmt == "markdown":
        # Empty cells, not "nan", where no model existed yet.
        cells = frame.astype(object).where(frame.notna(), "")
        return cells.to_markdown(index=False, floatfmt=".4g")
    if fmt == "csv":
        return frame.to_csv(index=False)
    return frame.to_latex(index=False, float_format="%.4g", na_rep="")
