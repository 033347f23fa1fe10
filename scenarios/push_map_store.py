"""The store of a push map's finished cells: one JSON file per cell, written the moment the cell's search ends.

A cell is filed under a key that hashes everything that decides its verdicts: the search (query, force range,
resolution) and the code version (:func:`code_version`). Running the same map again finds its finished cells by
key and skips them; a changed option or changed code gives new keys, so a stale cell is never reused. Each file is
written under a temporary name in the store's folder and renamed (atomic on POSIX), so an interrupted run leaves
whole cells or none.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import subprocess
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

from scenarios.max_push import MaxPushQuery

STORE_SCHEMA_VERSION = 1
"""Version of a stored cell's layout (part of its key)."""
KEY_LENGTH = 24
"""Hex digits of a cell key (96 bits of SHA-256)."""
VERDICT_PATHS = ("planner", "controller", "sim", "scenarios", "models")
"""The folders whose contents decide a verdict: a dirty tree is keyed by a hash of their changes."""
DIFF_HASH_LENGTH = 12
"""Hex digits of the hash of a dirty tree's changes."""
_GIT_TIMEOUT_S = 10.0
"""Longest a git call may take [s]."""
_ROOT = Path(__file__).resolve().parent.parent


def _git(*args: str) -> subprocess.CompletedProcess | None:
    try:
        return subprocess.run(["git", *args], cwd=_ROOT, capture_output=True, timeout=_GIT_TIMEOUT_S)
    except (OSError, subprocess.SubprocessError):
        return None


@lru_cache(maxsize=1)
def code_version() -> str:
    """The version of the code that runs the trials: the package version and git commit, and for a dirty tree
    ``-dirty-`` and a hash of the changes under :data:`VERDICT_PATHS` (tracked diffs and untracked files), so
    that editing the planner between two runs of a map invalidates its cells while editing the docs does not.
    Outside git: the package version alone."""
    from scenarios.result import Provenance

    provenance = Provenance.here()
    if provenance.git_commit is None:
        return provenance.version
    version, commit = provenance.version, provenance.git_commit.removesuffix("-dirty")
    digest = hashlib.sha256()
    diff = _git("diff", "HEAD", "--binary", "--", *VERDICT_PATHS)
    untracked = _git("ls-files", "--others", "--exclude-standard", "-z", "--", *VERDICT_PATHS)
    if diff is None or untracked is None:
        return f"{version}+{commit}-dirty-unknown"
    digest.update(diff.stdout)
    names = sorted(name for name in untracked.stdout.decode().split("\0") if name)
    for name in names:
        digest.update(name.encode() + b"\0")
        with contextlib.suppress(OSError):
            digest.update((_ROOT / name).read_bytes())
    if not diff.stdout and not names:
        return f"{version}+{commit}"
    return f"{version}+{commit}-dirty-{digest.hexdigest()[:DIFF_HASH_LENGTH]}"


def query_fields(query: MaxPushQuery) -> dict[str, Any]:
    """What a cell's search pushes, as JSON (the strategies spelled out as they will run)."""
    return {"direction_deg": query.direction_deg, "strategies": query.strategies_label, "feet": query.feet,
            "planner": query.planner, "push_time_s": query.push_time_s, "push_duration_s": query.push_duration_s,
            "scenario": query.scenario, "seed": query.seed, "push_phase": query.push_phase,
            "nmpc_solver": query.nmpc_solver, "wbc_solver": query.wbc_solver}


def cell_configuration(query: MaxPushQuery, max_force_N: float, resolution_N: float, version: str) -> dict[str, Any]:
    """Everything that decides a cell's verdicts."""
    return {"store_schema": STORE_SCHEMA_VERSION, "query": query_fields(query), "max_force_N": max_force_N,
            "resolution_N": resolution_N, "code_version": version}


def cell_key(configuration: dict[str, Any]) -> str:
    """The file name (without suffix) of a cell: a hash of its configuration."""
    text = json.dumps(configuration, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:KEY_LENGTH]


@dataclass(frozen=True)
class CellStore:
    """A folder of finished cells, ``<key>.json`` each.

    Attributes:
        root: the folder (created on the first save).
    """

    root: Path

    def path(self, configuration: dict[str, Any]) -> Path:
        return self.root / f"{cell_key(configuration)}.json"

    def load(self, configuration: dict[str, Any]) -> dict[str, Any] | None:
        """The stored cell of ``configuration``, or None (not stored, unreadable, or another configuration)."""
        path = self.path(configuration)
        try:
            document = json.loads(path.read_text())
        except (OSError, ValueError):
            return None
        if not isinstance(document, dict) or document.get("configuration") != configuration:
            return None
        cell = document.get("cell")
        return cell if isinstance(cell, dict) else None

    def save(self, configuration: dict[str, Any], cell: dict[str, Any]) -> Path:
        """Store ``cell`` under ``configuration``: temporary file in the folder, then an atomic rename."""
        path = self.path(configuration)
        self.root.mkdir(parents=True, exist_ok=True)
        temporary = path.with_name(f".{path.stem}.{os.getpid()}.partial.json")
        try:
            temporary.write_text(json.dumps({"configuration": configuration, "cell": cell}, indent=1))
            os.replace(temporary, path)
        finally:
            with contextlib.suppress(FileNotFoundError):
                temporary.unlink()
        return path
