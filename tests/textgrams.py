"""Word 4-grams of texts and templates: the overlap test between text sources."""

from __future__ import annotations

import re


def four_grams(text: str) -> set[tuple[str, ...]]:
    """Word 4-grams of a text or template, never across a {slot}."""
    grams = set()
    for part in re.split(r"\{[^}]*\}", text.lower()):
        words = re.findall(r"[a-z0-9']+", part)
        grams |= {tuple(words[i : i + 4]) for i in range(len(words) - 3)}
    return grams
