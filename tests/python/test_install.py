# popengine imported from an install prefix, as the README's Python section says: its commands and its Engine
# example, run as written.
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import popengine

README = Path(__file__).resolve().parents[2] / "README.md"


def readme_python_blocks():
    """The README's Python section: its indented blocks, each as one text."""
    section = README.read_text().split("\n## Python\n", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"(?:^    .*\n?)+", section, flags=re.M)
    return [re.sub(r"^    ", "", block, flags=re.M) for block in blocks]


def test_the_readme_example_runs_from_the_install_prefix(build_dir, tmp_path):
    shell, example = readme_python_blocks()
    # The README's commands run from a clone's root, where `build` is the build folder, with HOME a fresh folder;
    # Debian's python3 first on PATH, as on the machine the README is for.
    (tmp_path / "build").symlink_to(build_dir)
    home = tmp_path / "home"
    home.mkdir()
    (tmp_path / "example.py").write_text(example)
    env = dict(os.environ, HOME=str(home), PATH=os.path.dirname(sys.executable) + os.pathsep + os.environ["PATH"])
    env.pop("PYTHONPATH")
    # What the README's commands print (cmake's list of files) goes to stderr: stdout is the example's.
    script = "{\n" + shell + "\n} >&2\npython3 -c 'import popengine; print(popengine.__file__)'\npython3 example.py\n"
    done = subprocess.run(["bash", "-euo", "pipefail", "-c", script], cwd=tmp_path, env=env, check=True,
                          capture_output=True, text=True)
    module_file, *printed = done.stdout.strip().splitlines()
    assert Path(module_file).is_relative_to(home), module_file
    assert printed[:4] == [f"generation {g}" for g in (25, 50, 75, 100)], done.stdout
    assert printed[4].startswith("cpu") and printed[-1].endswith("(4, 25, 6) population 0: (320, 6) (320,)"), done.stdout

    # The installed module, and its stubs beside it, are the build's.
    prefix_path = re.search(r"PYTHONPATH=(\S+)", shell).group(1).replace("$HOME", str(home)).strip('"')
    assert (Path(prefix_path) / "popengine.pyi").read_text() == Path(popengine.__file__).with_name("popengine.pyi").read_text()
    code = ("import json, popengine; e = popengine.Engine(popengine.Backend('cpu'), popengine.walk(), population=24, "
            "max_generations=5, seed=9); print(json.dumps(e.run()['cost'].tolist()))")
    installed = subprocess.run([sys.executable, "-c", code], env=dict(env, PYTHONPATH=prefix_path), check=True,
                               capture_output=True, text=True)
    here = popengine.ga(backend="cpu", population=24, mi=5, seed=9)
    assert json.loads(installed.stdout) == here["cost"].tolist()
