"""Figure helpers: long object and target ids are drawn short, so they cannot squeeze a figure's axes."""

from __future__ import annotations

import pytest

from bootstrap.report.figures import LABEL_CHARS, short_label


@pytest.mark.parametrize("text", ["sponge_s", "x" * LABEL_CHARS, ""])
def test_a_label_within_the_limit_is_unchanged(text):
    """An id of at most LABEL_CHARS characters is drawn as it is."""
    assert short_label(text) == text


def test_a_long_id_keeps_its_head_and_tail_within_the_limit():
    """A 100-character id is cut to LABEL_CHARS with an ellipsis in the middle; ids differing at the end stay apart."""
    first, second = "a" * 98 + "_1", "a" * 98 + "_2"
    shown = short_label(first)
    assert len(shown) == LABEL_CHARS and "\u2026" in shown
    assert shown.startswith("aaaa") and shown.endswith("_1")
    assert short_label(first) != short_label(second)
