"""The README and every page under docs/: links resolve, named modules and files exist, snippets run.

A page is the README or any ``docs/*.md``. For each page:

* every relative Markdown link (``[text](path)`` or ``![alt](path)``) points at a file of the repo;
* every module path it names in backticks (``stackelberg_env.x.y``, ``planners.x``, ``styles.x``)
  imports, attributes included, and every file path it names (``examples/...py``) exists;
* every ``se.name`` it uses is a public name of the package;
* every ```` ```python ```` block runs as printed (in a scratch folder);
* every ``stackelberg-sim SUBCOMMAND`` of a ```` ```bash ```` block is a real subcommand.
"""

from __future__ import annotations

import importlib
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
IDS = [str(p.relative_to(ROOT)) for p in PAGES]
LAYOUT = ROOT / "docs" / "layout.md"  # the package map; the README's "Where things live" links it


def _text(page: Path) -> str:
    return page.read_text(encoding="utf-8")


def test_there_are_docs_pages_and_the_readme_links_them_all():
    docs = [p for p in PAGES if p.parent.name == "docs"]
    assert len(docs) >= 6
    readme = _text(ROOT / "README.md")
    missing = [p.name for p in docs if f"(docs/{p.name})" not in readme]
    assert not missing, f"README does not link {missing}"


def test_readme_is_a_front_door():
    lines = _text(ROOT / "README.md").splitlines()
    assert len(lines) < 200, f"README has {len(lines)} lines"
    commands = [line for line in lines[:40] if line.startswith(("python3 -m venv", "pip install torch"))]
    assert len(commands) == 2, commands


@pytest.mark.parametrize("page", PAGES, ids=IDS)
def test_links_resolve(page):
    links = re.findall(r"!?\[[^\]]*\]\(([^)\s]+)\)", _text(page))
    for link in links:
        if re.match(r"[a-z]+://", link) or link.startswith("#"):
            continue
        target = (page.parent / link.split("#", 1)[0]).resolve()
        assert target.exists(), f"{page.name}: broken link {link}"


@pytest.mark.parametrize("page", PAGES, ids=IDS)
def test_named_modules_and_files_exist(page):
    text = _text(page)
    for dotted in sorted(set(re.findall(r"`((?:stackelberg_env|planners|styles)(?:\.\w+)+)", text))):
        parts = dotted.split(".")
        for cut in range(len(parts), 0, -1):  # the longest importable prefix, then attributes
            try:
                obj = importlib.import_module(".".join(parts[:cut]))
                break
            except ModuleNotFoundError:
                continue
        for attr in parts[cut:]:
            obj = getattr(obj, attr)
    for path in re.findall(r"`((?:stackelberg_env|planners|styles|examples|tests|docs)/[\w/.]+\.(?:py|toml|md|png))`", text):
        assert (ROOT / path).exists(), f"{page.name}: {path}"
    import stackelberg_env as se

    for name in re.findall(r"`se\.(\w+)", text):
        assert hasattr(se, name), f"{page.name}: se.{name}"


@pytest.mark.parametrize("page", PAGES, ids=IDS)
def test_python_snippets_run(page, tmp_path, monkeypatch, capsys):
    blocks = re.findall(r"```python\n(.*?)```", _text(page), flags=re.S)
    monkeypatch.chdir(tmp_path)
    for block in blocks:
        exec(compile(block, str(page), "exec"), {})
    if page.name == "README.md":
        out = capsys.readouterr().out
        assert "host's last decision" in out and "lane 2 -> 1" in out


@pytest.mark.parametrize("page", PAGES, ids=IDS)
def test_cli_subcommands_exist(page, capsys):
    from stackelberg_env.cli import main

    blocks = re.findall(r"```bash\n(.*?)```", _text(page), flags=re.S)
    subcommands = {m for block in blocks for m in re.findall(r"stackelberg-sim (\w+)", block)}
    for sub in sorted(subcommands):
        assert main([sub, "--help"]) == 0, f"{page.name}: stackelberg-sim {sub}"
    capsys.readouterr()


def _package_map() -> list[tuple[str, str]]:
    """(top folder, entry) rows of the package map (docs/layout.md, linked from the README's
    "Where things live"): ``planners/``, ``  game/`` -> ("planners", "game/"), ``  cli.py`` ->
    ("stackelberg_env", "cli.py")."""
    text = _text(LAYOUT)
    block = text[text.index("# Where things live"):]
    block = block[block.index("```") + 3:]
    block = block[:block.index("```")]
    rows, top = [], None
    for line in block.splitlines():
        m = re.match(r"^(\s*)(\S+/?)(\s|$)", line)
        if not m or line.startswith(" " * 10):
            continue
        if not m.group(1):
            top = m.group(2).rstrip("/")
            rows.append((top, ""))
        else:
            rows.append((top, m.group(2)))
    return rows


def test_readme_package_map_is_the_tree():
    """Every folder and module the package map names exists, and every subpackage of planners and
    stackelberg_env (and every top-level folder of the repo that holds code) is in the map."""
    rows = _package_map()
    named = set()
    for top, entry in rows:
        path = ROOT / top / entry.rstrip("/")
        assert path.exists(), f"package map names {top}/{entry}, which does not exist"
        named.add((ROOT / top / entry.rstrip("/")).resolve())
    for top in ("planners", "stackelberg_env"):
        for init in sorted((ROOT / top).glob("*/__init__.py")):
            if init.parent.name != "__pycache__":
                assert init.parent.resolve() in named or any(str(init.parent.relative_to(ROOT / top)) + "/" in e for t, e in rows if t == top), f"{init.parent.relative_to(ROOT)} is missing from the package map"
    for folder in ("styles", "planners", "stackelberg_env", "docs", "examples"):
        assert (ROOT / folder).resolve() in named, f"{folder}/ is missing from the package map"


def test_readme_package_map_names_every_module_and_docs_page():
    """Each public module of planners/, planners/game/ and the top level of stackelberg_env/ and
    stackelberg_env/agents/ is named in the package map's text, and so is every docs page."""
    text = _text(LAYOUT)
    block = text[text.index("# Where things live"):]
    block = block[: block.index("```", block.index("```") + 3)].lower()
    words = set(re.findall(r"[a-z_]+", block))
    for folder in ("planners", "planners/game", "stackelberg_env", "stackelberg_env/agents"):
        for module in sorted((ROOT / folder).glob("*.py")):
            if not module.stem.startswith("_"):
                assert module.stem in words, f"{folder}/{module.name} is not in the package map"
    for page in sorted((ROOT / "docs").glob("*.md")):
        assert page.stem.lower() in words, f"docs/{page.name} is not in the package map's docs row"
