"""The results table (the paper's Table I and more) in Markdown, CSV, LaTeX or JSON.

Markdown goes straight through tabulate (what pandas' ``to_markdown`` calls, with the
same arguments: the same text), so that ``bootstrap table`` need not import pandas;
CSV and LaTeX use pandas.
"""

from __future__ import annotations

import json
from typing import Any, Sequence

from bootstrap.errors import BadInput, shown

FORMATS = ("markdown", "csv", "latex", "json")


def check_format(fmt: str) -> str:
    """``fmt`` (``--format``) if it is one of `FORMATS`, else `BadInput` listing them."""
    if fmt not in FORMATS:
        raise BadInput(f"--format {shown(fmt)}: must be one of {', '.join(FORMATS)}")
    return fmt


def format_table(rows: Sequence[dict[str, Any]], columns: Sequence[str], fmt: str) -> str:
    """Render rows with the given columns; json is a list of objects with exactly those keys."""
    check_format(fmt)
    if fmt == "json":
        return json.dumps([{column: row.get(column) for column in columns} for row in rows])
    if fmt == "markdown":
        from tabulate import tabulate

        # Empty cells, not "nan" or "None", where no model existed yet.
        cells = [["" if row.get(column) is None else row.get(column) for column in columns] for row in rows]
        return tabulate(cells, headers=list(columns), tablefmt="pipe", floatfmt=".4g", showindex=False)
    import pandas as pd

    frame = pd.DataFrame([{column: row.get(column) for column in columns} for row in rows], columns=list(columns))
    # Without pandas' final newline: the caller prints one, and a CSV must not end in an empty record.
    if fmt == "csv":
        return frame.to_csv(index=False).rstrip("\n")
    return frame.to_latex(index=False, float_format="%.4g", na_rep="").rstrip("\n")
