"""docs/development.md's file map is the tree: every source, bench and example file is
named in its folder's row, and a row names no file its folder lacks."""
import pathlib
import re

ROOT = pathlib.Path(__file__).resolve().parents[2]
FOLDERS = ("rust", "python/shoulderfire", "benches", "examples")
SUFFIXES = {".rs", ".py", ".pyi", ".html", ".js", ".css"}


def _rows():
    """folder -> the file names its row of the map names in backticks."""
    rows = {}
    for line in (ROOT / "docs" / "development.md").read_text().splitlines():
        m = re.match(r"\| `([^`]+/)` \| (.*) \|$", line)
        if m:
            rows[m.group(1).rstrip("/")] = set(re.findall(r"`([A-Za-z_][\w.]*\.(?:rs|py|pyi|html|js|css))`",
                                                          m.group(2)))
    return rows


def _tree():
    """folder -> its files (mod.rs and __init__.py of a subfolder speak through the row)."""
    out = {}
    for top in FOLDERS:
        for p in (ROOT / top).rglob("*"):
            if p.is_file() and p.suffix in SUFFIXES and "__pycache__" not in p.parts \
                    and not (p.name in ("mod.rs", "__init__.py") and p.parent != ROOT / "python" / "shoulderfire"):
                out.setdefault(str(p.parent.relative_to(ROOT)), set()).add(p.name)
    return out


def test_every_file_is_in_the_map_and_the_map_names_only_files():
    rows, tree = _rows(), _tree()
    missing = {d: sorted(files - rows.get(d, set())) for d, files in tree.items() if files - rows.get(d, set())}
    assert not missing, f"files docs/development.md does not name, by folder: {missing}"
    present = {d: {p.name for p in (ROOT / d).iterdir() if p.is_file()} for d in rows if (ROOT / d).is_dir()}
    stale = {d: sorted(names - present.get(d, set())) for d, names in rows.items()
             if d.startswith(FOLDERS) and names - present.get(d, set())}
    assert not stale, f"files docs/development.md names that are not there: {stale}"
