"""The planner tests import their helpers from ``planner_testing`` in this folder (also from sub-folders)."""

from __future__ import annotations

import sys
from pathlib import Path

HERE = str(Path(__file__).resolve().parent)
if HERE not in sys.path:
    sys.path.insert(0, HERE)
