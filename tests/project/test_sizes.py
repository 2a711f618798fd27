"""No source file over 700 lines (a Rust file counted before its tests), no function over
90 lines (from its signature to its end, docstring included): a file or a function that
grows past them is doing several jobs (CONTRIBUTING, "Sizes")."""
import ast
import pathlib
import re

ROOT = pathlib.Path(__file__).resolve().parents[2]
MAX_FILE, MAX_FUNCTION = 700, 90


def _python_files():
    return sorted((ROOT / "python" / "shoulderfire").rglob("*.py"))


def _rust_files():
    return sorted((ROOT / "rust").rglob("*.rs"))


def _rust_code_lines(path):
    """The lines before the file's `#[cfg(test)]` module."""
    lines = path.read_text().splitlines()
    for i, line in enumerate(lines):
        if line.startswith("#[cfg(test)]"):
            return lines[:i]
    return lines


def test_no_source_file_is_over_700_lines():
    long = {str(p.relative_to(ROOT)): n for p in _python_files() if (n := len(p.read_text().splitlines())) > MAX_FILE}
    long.update({str(p.relative_to(ROOT)): n for p in _rust_files() if (n := len(_rust_code_lines(p))) > MAX_FILE})
    assert not long, long


def _rust_functions(path):
    """(name, lines) of every fn in a Rust file's code: from `fn` to the brace that closes
    at its own indentation."""
    lines = _rust_code_lines(path)
    for i, line in enumerate(lines):
        m = re.match(r"^(\s*)(?:pub(?:\([a-z]+\))? )?(?:const )?(?:unsafe )?fn (\w+)", line)
        if m and not line.rstrip().endswith(";"):
            close = re.compile("^" + m.group(1) + r"\}")
            end = next((j for j in range(i + 1, len(lines)) if close.match(lines[j])), i)
            yield m.group(2), end - i + 1


def test_no_function_is_over_90_lines():
    long = []
    for p in _python_files():
        for node in ast.walk(ast.parse(p.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                n = node.end_lineno - node.lineno + 1
                if n > MAX_FUNCTION:
                    long.append((str(p.relative_to(ROOT)), node.name, n))
    for p in _rust_files():
        long += [(str(p.relative_to(ROOT)), name, n) for name, n in _rust_functions(p) if n > MAX_FUNCTION]
    assert not long, long
