"""Run Python code in a fresh interpreter (the environment tests' rendering checks)."""

from __future__ import annotations

import os
import subprocess
import sys


def run_python(code: str, launcher: tuple[str, ...] = (), env: dict[str, str] | None = None) -> str:
    """Run ``code`` in a fresh interpreter (started through ``launcher``, with the environment
    variables ``env`` added) and return its output.

    The rendering tests run there: once Mesa (EGL or OSMesa) is loaded into a process,
    importing triton (torch's compiler, which the training tests load) segfaults in it, as
    both bring their own LLVM. A subprocess keeps Mesa out of the pytest process.
    """
    out = subprocess.run(
        [*launcher, sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=600,
        env={**os.environ, **(env or {})},
    )
    assert out.returncode == 0, out.stderr
    return out.stdout
