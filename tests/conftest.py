"""Test set-up: the scripts of ``examples/`` are importable as modules (their tests call their
functions), e.g. ``import g1_inverse_dynamics``."""

from __future__ import annotations

import sys
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
sys.path.insert(0, str(EXAMPLES))
