"""The README's two set-up commands are the ones CI runs."""
import pathlib
import re

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _readme_commands():
    text = (ROOT / "README.md").read_text()
    return re.findall(r"```(?:bash|sh)\n(.*?)\n```", text, flags=re.S)


def test_ci_runs_the_readme_test_command():
    test_cmd = ('MATURIN_PEP517_ARGS="--features test-hooks" pip install ".[test]" && cargo test --profile '
                'test-release --tests && python -m pytest -n 2')
    assert test_cmd in _readme_commands()
    ci = (ROOT / ".ci" / "run").read_text().splitlines()
    assert test_cmd in ci
    # `set -e` ignores a failure before the last command of an && list: CI must check the
    # list's status itself, right after it.
    after = [line for line in ci[ci.index(test_cmd) + 1:] if not line.lstrip().startswith("#")]
    assert after[:2] == ["status=$?", 'if [ "$status" -ne 0 ]; then exit "$status"; fi']


def test_readme_main_command_runs_simulate():
    assert "pip install . && shoulderfire simulate" in _readme_commands()


def test_quick_start_runs_and_says_true_things():
    text = (ROOT / "docs" / "getting-started.md").read_text()
    block = re.search(r"## Quick start \(Python\)\n\n```python\n(.*?)\n```", text, flags=re.S).group(1)
    ns = {}
    exec(compile(block, "the quick start", "exec"), ns)
    sf = ns["sf"]
    default = sf.simulate()
    assert f"{default.theta_end:.2e}".replace("e-03", "e-3") in block and f"{default.peak_recoil:.4f}" in block


def test_the_inputs_page_holds_the_plausible_table():
    from shoulderfire.util import plausible

    text = (ROOT / "docs" / "inputs.md").read_text()
    for name, r in plausible.PLAUSIBLE.items():
        assert f"| `{name}` | {r.low:g} | {r.high:g} | {r.unit} | {r.basis} |" in text, name


def test_the_readme_names_the_wheel_the_release_workflow_builds():
    """The README's example wheel carries the manylinux tag of the release workflow's
    Linux builds (maturin-action's `manylinux:` setting)."""
    workflow = (ROOT / ".github" / "workflows" / "release.yml").read_text()
    policies = set(re.findall(r'manylinux:\s*"?([\w.]+)"?', workflow))
    assert policies == {"2014"}, policies
    readme = (ROOT / "README.md").read_text()
    wheels = re.findall(r"shoulderfire-[\w.]+-cp39-abi3-([\w.]+)\.whl", readme)
    assert wheels and all("manylinux2014" in w for w in wheels if "linux" in w), wheels
