"""Every path under tests/ that the sources and docs name exists (no stale ``tests/env/``)."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
WHERE = ["README.md", "docs", "stackelberg_env", "planners", "styles", "tests", "examples"]
PATTERN = re.compile(r"\btests/[A-Za-z0-9_/]+\.py\b")


def named_test_paths() -> dict[str, str]:
    """{path named: first file naming it} over the project's text files."""
    found: dict[str, str] = {}
    for where in WHERE:
        base = ROOT / where
        files = [base] if base.is_file() else sorted(p for p in base.rglob("*") if p.suffix in (".py", ".md", ".toml"))
        for f in files:
            for name in PATTERN.findall(f.read_text(encoding="utf-8")):
                found.setdefault(name, str(f.relative_to(ROOT)))
    return found


def test_every_named_test_path_exists():
    named = named_test_paths()
    assert "tests/envs/test_properties.py" in named  # the scan sees the references it must check
    missing = {name: by for name, by in named.items() if not (ROOT / name).is_file()}
    assert missing == {}
