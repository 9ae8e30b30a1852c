"""File types of the figures (``--format`` of reproduce, sweep and compare), without matplotlib."""

from __future__ import annotations

from pathlib import Path

__all__ = ["FIGURE_FORMATS", "figure_suffix", "stable_metadata"]

FIGURE_FORMATS = ("png", "pdf", "svg")  # --format of reproduce, sweep and compare


def figure_suffix(fmt: str, option: str = "--format") -> str:
    """``".png"``, ``".pdf"`` or ``".svg"`` for ``fmt``; anything else is a ValueError naming ``option``."""
    if fmt not in FIGURE_FORMATS:
        raise ValueError(f"{option} must be one of {', '.join(FIGURE_FORMATS)}, got {fmt!r}")
    return "." + fmt


def stable_metadata(path: "str | Path") -> "dict | None":
    """savefig metadata without the creation date for PDF and SVG, so that the same figure gives the
    same bytes whenever it is drawn (PNG carries no date)."""
    suffix = Path(path).suffix.lower()
    return {".pdf": {"CreationDate": None}, ".svg": {"Date": None}}.get(suffix)
