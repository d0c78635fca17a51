"""wbc: hierarchical whole-body control in Rust, for Python."""

from wbc._wbc import QP, WbcError

__all__ = ["QP", "WbcError"]
