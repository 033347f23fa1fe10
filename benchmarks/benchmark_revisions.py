"""Revisions of this repository for the benchmarks that compare against one (``--baseline``): checked before
anything runs, then exported with ``git archive`` into a scratch directory."""

from __future__ import annotations

import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def check_revision(revision: str) -> str:
    """The commit ``revision`` names in this repository.

    Raises:
        SystemExit: a one-line error naming ``--baseline`` when git does not know the revision.
    """
    found = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--verify", "--quiet", f"{revision}^{{commit}}"],
                           capture_output=True, text=True)
    if found.returncode != 0:
        raise SystemExit(f"--baseline {revision!r} is not a commit of this repository")
    return found.stdout.strip()


def export(revision: str, into: Path) -> Path:
    """The tree of ``revision`` (a git revision of this repository) written under ``into``."""
    tree = into / revision.replace("/", "_")
    tree.mkdir()
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", revision], check=True, capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(tree)], input=archive, check=True)
    return tree
