"""The package imports and its errors are ValueErrors, as documented."""

import wbc


def test_errors_are_value_errors() -> None:
    assert issubclass(wbc.WbcError, ValueError)
