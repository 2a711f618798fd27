"""Every Python example in the README and the documentation pages runs, so none can go
stale: each page's ```python blocks in order, in one namespace per page (as a reader
would type them), in a scratch folder. A block whose first line is ``# not run`` (it
needs a cluster, say) is skipped."""
import os
import pathlib
import re

import matplotlib

matplotlib.use("Agg")

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def _blocks(page):
    return [b for b in re.findall(r"```python\n(.*?)\n```", page.read_text(), flags=re.S)
            if not b.lstrip().startswith("# not run")]


@pytest.mark.parametrize("page", [p for p in PAGES if _blocks(p)], ids=lambda p: p.name)
def test_the_examples_of_a_page_run(page, tmp_path, monkeypatch, capsys):
    import matplotlib.pyplot as plt

    monkeypatch.chdir(tmp_path)
    namespace = {"__name__": f"example_{page.stem}"}
    for i, block in enumerate(_blocks(page)):
        try:
            exec(compile(block, f"{page.name}, example {i + 1}", "exec"), namespace)
        except Exception as exc:  # name the page and the block
            raise AssertionError(f"{page.name}, example {i + 1} fails: {exc!r}\n{block}") from exc
        plt.close("all")
    assert os.getcwd() == str(tmp_path)
