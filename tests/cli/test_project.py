"""Project contracts: the README quick start and CI agree; the CLI starts light."""

import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _quick_start() -> list[str]:
    text = (ROOT / "README.md").read_text()
    block = text.split("```", 2)[1]
    return [line for line in block.splitlines() if line.strip()]


def test_readme_opens_with_two_commands_and_ci_runs_the_second():
    lines = _quick_start()
    assert len(lines) == 2
    assert "tactile " in lines[0] and "pip install" in lines[0]
    assert "pytest" in lines[1]
    ci = (ROOT / ".ci" / "run").read_text().splitlines()
    assert lines[1] in ci


def test_cli_help_does_not_import_the_numerics():
    code = (
        "import sys; from tactile import cli; "
        "import contextlib, io; "
        "buf = io.StringIO()\n"
        "with contextlib.redirect_stdout(buf):\n"
        "    try:\n        cli.main(['--help'])\n    except SystemExit:\n        pass\n"
        "heavy = [m for m in ('scipy', 'numpy', 'matplotlib', 'rerun', 'filterpy', 'pymunk') "
        "if m in sys.modules]\n"
        "print(','.join(heavy))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""
