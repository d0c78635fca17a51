"""wbc: hierarchical whole-body control in Rust, for Python."""

from wbc._wbc import WbcError

__all__ = ["WbcError"]
