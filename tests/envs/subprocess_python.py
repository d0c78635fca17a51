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


def check_env_rendered(module: str, env_class: str, mode: str) -> list[str]:
    """Gymnasium's ``check_env`` on ``module.env_class(action_mode=mode)`` with ``rgb_array``
    rendering at 160 x 120, in a fresh interpreter; returns the printed shape, dtype and whether
    the frame is not blank, as words (``["(120,", "160,", "3)", "uint8", "True"]`` when right)."""
    code = (
        "from gymnasium.utils.env_checker import check_env\n"
        f"from {module} import {env_class}\n"
        f"env = {env_class}(action_mode={mode!r}, render_mode='rgb_array', width=160, height=120)\n"
        "check_env(env)\n"
        "frame = env.render()\n"
        "print(frame.shape, frame.dtype, frame.std() > 0)\n"
        "env.close()\n"
    )
    return run_python(code).split()
