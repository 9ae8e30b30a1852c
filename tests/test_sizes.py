"""No function over 60 lines and no class over 200 in stackelberg_env, planners or styles (read with ``ast``)."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LIMITS = {ast.FunctionDef: 60, ast.AsyncFunctionDef: 60, ast.ClassDef: 200}


def oversized(path: Path, root: Path = ROOT) -> list[str]:
    """``file:line name (N lines > limit)`` for every function or class of ``path`` over its limit."""
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        limit = LIMITS.get(type(node))
        if limit is not None and node.end_lineno - node.lineno + 1 > limit:
            out.append(f"{path.relative_to(root)}:{node.lineno} {node.name} ({node.end_lineno - node.lineno + 1} lines > {limit})")
    return out


@pytest.mark.parametrize("package", ["stackelberg_env", "planners", "styles"])
def test_no_function_or_class_over_its_limit(package):
    files = sorted((ROOT / package).rglob("*.py"))
    assert files
    assert [entry for f in files for entry in oversized(f)] == []


def test_the_size_check_counts_lines(tmp_path):
    f = tmp_path / "probe.py"
    f.write_text("def long():\n" + "    x = 1\n" * 60 + "\n\nclass Short:\n    pass\n")
    assert oversized(f, tmp_path) == ["probe.py:1 long (61 lines > 60)"]
