"""``pathsweep report RUN_DIR... --out FILE [--reference REF_DIR] [--title T]``.

Writes one self-contained HTML page (no external URL; videos, frames and plots embedded) that
compares the runs, and their reference when there is one. See :mod:`pathsweep.report`.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .. import cli
from ..errors import one_line


def add_parser(subparsers) -> argparse.ArgumentParser:
    parser = subparsers.add_parser(
        "report",
        help="write a self-contained HTML page comparing runs (videos, crops, plots, table)",
        description=(
            "Write one self-contained HTML page (it works offline; everything is embedded) comparing "
            "the render folders RUN_DIR...: a table of method, samples, timings, disk and memory, error "
            "and flicker; the animations side by side; a crop viewer; the per-frame metrics. The "
            "reference is --reference, or else the one named by a run's metrics.json if it exists."
        ),
        allow_abbrev=False,
    )
    parser.add_argument("runs", nargs="+", metavar="RUN_DIR", type=Path, help="render folders to compare")
    parser.add_argument("--out", metavar="FILE", required=True, type=Path, help="the HTML file to write")
    parser.add_argument(
        "--reference",
        metavar="REF_DIR",
        type=Path,
        help="reference folder (default: the reference named in a run's metrics.json, if it exists)",
    )
    parser.add_argument("--title", metavar="T", help="page title (default 'pathsweep report')")
    return parser


def _warn(message: str) -> None:
    print(f"warning: {one_line(message)}", file=sys.stderr)


def run(args: argparse.Namespace) -> int:
    from .. import report

    for path in args.runs:
        if not path.is_dir():
            raise cli.UsageError(f"argument RUN_DIR: {path}: {'not a folder' if path.exists() else 'no such folder'}")
    if args.reference is not None and not args.reference.is_dir():
        what = "not a folder" if args.reference.exists() else "no such folder"
        raise cli.UsageError(f"argument --reference: {args.reference}: {what}")
    if args.out.is_dir():
        raise cli.UsageError(f"argument --out: {args.out} is a folder; give the HTML file to write")
    if args.title is not None and not args.title.strip():
        raise cli.UsageError("argument --title: must not be empty")

    try:
        built = report.build_report(args.runs, reference=args.reference, title=args.title, warn=_warn)
    except report.ReportError as exc:
        raise cli.UsageError(f"argument {exc.argument}: {exc}") from None

    args.out.absolute().parent.mkdir(parents=True, exist_ok=True)
    report.write_report(args.out, built.html)
    size = len(built.html.encode("utf-8"))
    ref = f", reference {built.reference.path}" if built.reference is not None else ", no reference"
    n = len(built.runs)
    print(f"wrote {args.out}: {n} run{'s' if n != 1 else ''}{ref}, {size / 2**20:.1f} MiB")
    return cli.EXIT_OK
