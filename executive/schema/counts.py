"""Counts in what bt-exec says: "1 PoI", "2 PoIs", "0/1 PoI reached"."""

from __future__ import annotations


def counted(n: int, noun: str, plural: str | None = None) -> str:
    """``n`` and the noun, singular for exactly one: counted(1, "PoI") is "1 PoI", counted(3, "PoI") "3 PoIs"."""
    return f"{n} {noun if n == 1 else plural or noun + 's'}"


def noun_for(n: int, noun: str, plural: str | None = None) -> str:
    """The noun alone, as it follows ``n`` (a total: "3/1 PoI" never, "0/1 PoI" and "2/5 PoIs")."""
    return noun if n == 1 else plural or noun + "s"
