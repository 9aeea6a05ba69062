"""The examples in the docstrings run and print what they say."""

from __future__ import annotations

import doctest
import inspect
import re

import pytest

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


FUNCTIONS = [n for n in iemd.__all__ if inspect.isfunction(getattr(iemd, n))]


@pytest.mark.parametrize("name", FUNCTIONS)
def test_every_parameter_is_documented_with_its_default(name: str) -> None:
    """Each parameter appears in the docstring's Parameters section, and one
    with a default value says "default" there (units are part of the
    description: the test cannot read them, the review does)."""
    f = getattr(iemd, name)
    doc = f.__doc__ or ""
    sig = inspect.signature(f)
    for p in sig.parameters.values():
        if p.kind is p.VAR_KEYWORD:
            assert "**options" in doc or "**kwargs" in doc, (name, p.name)
            continue
        m = re.search(rf"^ {{4}}{re.escape(p.name)} :[^\n]*(?:\n {{8,}}[^\n]*)*", doc, re.M)
        assert m, f"{name}(): parameter {p.name} is not documented"
        if p.default is not p.empty and p.name != "x":
            assert "default" in m.group(0), f"{name}(): the default of {p.name} is not stated"
