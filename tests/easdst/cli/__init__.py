"""Tests of the command line (:mod:`easdst.cli`)."""

from __future__ import annotations

from easdst.cli import main


def run_cli(argv: list[str]) -> int:
    """Run ``easdst ARGV`` in this process; its exit status (0 when it returns)."""
    try:
        main(argv)
    except SystemExit as exc:
        return int(exc.code or 0)
    return 0
