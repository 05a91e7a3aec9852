"""The README's two commands are exactly what CI runs first (.ci/run); after them
CI runs only the checks docs/install.md names (tools/check_wheels.py)."""

import os
import re

ROOT = os.path.join(os.path.dirname(__file__), os.pardir)


def read(name):
    with open(os.path.join(ROOT, name)) as fh:
        return fh.read()


def test_ci_runs_the_two_readme_commands_verbatim():
    ci_commands = [line for line in read(".ci/run").splitlines()
                   if line and not line.startswith("#") and not line.startswith("set ")
                   and not line.startswith("cd ")]
    readme_blocks = re.findall(r"```(?:bash|sh)\n(.*?)```", read("README.md"), re.S)
    readme_first_block = readme_blocks[0].strip().splitlines()
    assert ci_commands[:2] == readme_first_block
    assert len(readme_first_block) == 2
    assert ci_commands[2:] == [".venv/bin/python tools/check_wheels.py"]
    assert "tools/check_wheels.py" in read("docs/install.md")
