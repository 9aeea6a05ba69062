"""The examples in the docstrings run and print what they say."""

from __future__ import annotations

import doctest

import iemd


def test_docstring_examples() -> None:
    result = doctest.testmod(iemd, extraglobs={"iemd": iemd}, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted >= 5
    assert result.failed == 0


def test_every_public_function_documents_an_example() -> None:
    for name in iemd.__all__:
        obj = getattr(iemd, name)
        if callable(obj):
            assert obj.__doc__ and "Example" in obj.__doc__, name
