"""Regenerate the shipped demonstration and its stored segmentation in ``bootstrap/primitives/data/``.

Usage: ``python -m bootstrap.primitives.make_demonstration [output.csv]``

Synthesises the demonstration with the fixed `DEMONSTRATION_SEED`, writes it as CSV
(columns t_s, x_m, y_m, after one ``#`` provenance line), segments the file as written
and stores that segmentation beside it with its key (`segmentation.RECORD_FILE`, or
``<output>_segmentation.json``), then prints what the segmentation found next to the
generation truth.
"""

from __future__ import annotations

import sys
from pathlib import Path

from bootstrap.primitives.demonstration import (
    DEMONSTRATION_SEED,
    generate_demonstration,
    load_demonstration,
    save_demonstration,
    shipped_demonstration_path,
)
from bootstrap.primitives.segmentation import RECORD_FILE, save_segmentation_record, segment_demonstration


USAGE = "python -m bootstrap.primitives.make_demonstration [output.csv]"


def main(argv: list[str] | None = None) -> int:
    """Write the demonstration file and its segmentation record; returns the exit code."""
    args = sys.argv[1:] if argv is None else argv
    if args[:1] in (["-h"], ["--help"]):
        print(__doc__.strip())
        return 0
    if len(args) > 1 or (args and args[0].startswith("-")):
        # An option is not a file name: "--help" would otherwise be written as a demonstration.
        print(f"make_demonstration: {' '.join(args)}: give at most one output .csv path (usage: {USAGE})", file=sys.stderr)
        return 2
    path = Path(args[0]) if args else shipped_demonstration_path()
    record_path = path.with_name(RECORD_FILE if not args else f"{path.stem}_segmentation.json")
    demo = generate_demonstration(DEMONSTRATION_SEED)
    comment = (
        f"synthetic wiping demonstration, bootstrap.primitives.make_demonstration, seed {DEMONSTRATION_SEED}, "
        f"true period {demo.true_period_s:.4f} s, true transient end {demo.true_transient_end_s:.4f} s"
    )
    path.parent.mkdir(parents=True, exist_ok=True)
    save_demonstration(demo, path, comment)
    written = load_demonstration(path)
    segmentation = segment_demonstration(written.t_s, written.xy_m)
    save_segmentation_record(written, segmentation, record_path)
    print(f"wrote {path}: {demo.t_s.size} samples, {demo.t_s[-1]:.2f} s, and {record_path}")
    print(f"period: true {demo.true_period_s:.4f} s, segmented {segmentation.period_s:.4f} s")
    print(f"transient end: true {demo.true_transient_end_s:.3f} s, segmented {segmentation.transient_end_s:.3f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
