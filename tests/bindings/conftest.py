"""The binding tests share ``tests/example_loader.py`` with the example tests."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
