"""The repository as a product: every path of ours that the docs, the configs and the code's comments name
exists, so that a reader who follows one lands on a file (files moved in a reorganization leave such
references behind)."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SEARCHED = ["README.md", "pyproject.toml", "docs", "leggedrl", "conf", "scripts", "benchmarks", "tests"]
SUFFIXES = {".md", ".py", ".yaml", ".sh", ".toml", ".xml"}
# a path under one of this project's top-level folders, e.g. leggedrl/tools/policy.py or conf/robot/a1.yaml
OUR_PATH = re.compile(
    r"(?<![\w/.-])(?:leggedrl|conf|scripts|benchmarks|docs|tests)/[\w./-]+\.(?:py|md|yaml|sh|pt|onnx|xml|json)"
)
# named on purpose though gone: a runner of earlier sessions, named where its commands are recorded; a
# comment inside a robot model whose sha256 the shipped policy pins (editing it would break the policy)
GONE_ON_PURPOSE = {"scripts/gpu_session.sh", "tests/test_robots.py"}


def searched_files() -> list[Path]:
    files = []
    for name in SEARCHED:
        path = ROOT / name
        files += [path] if path.is_file() else [p for p in sorted(path.rglob("*")) if p.suffix in SUFFIXES]
    return [f for f in files if "__pycache__" not in f.parts]


def test_every_path_of_ours_that_a_file_names_exists():
    missing = sorted(
        f"{file.relative_to(ROOT)}: {named}"
        for file in searched_files()
        for named in set(OUR_PATH.findall(file.read_text(errors="replace")))
        if named not in GONE_ON_PURPOSE and not (ROOT / named).exists()
    )
    assert not missing, "paths named but not in the repository:\n" + "\n".join(missing)


def test_the_path_pattern_finds_our_paths_and_not_other_projects():
    text = "see leggedrl/tools/policy.py and `conf/robot/a1.yaml`; rsl_rl/modules/actor_critic.py is theirs"
    assert OUR_PATH.findall(text) == ["leggedrl/tools/policy.py", "conf/robot/a1.yaml"]
    assert OUR_PATH.findall("legged_gym/envs/base/legged_robot.py, mjlab/tests/x.py") == []


def test_the_config_layout_in_the_docs_lists_every_option_of_each_group():
    """docs/config.md's `conf/` tree: a group line `algo/collector/   graphed | lean | torchrl` names exactly the
    files in that folder, so that a new option (or a changed default's name) shows up there."""
    text = (ROOT / "docs" / "config.md").read_text()
    layout = text.split("```\nconf/\n", 1)[1].split("```", 1)[0]
    groups = {}
    for line in layout.splitlines():
        match = re.match(r"\s+([\w/]+)/\s{2,}([\w| ]+)$", line)  # options written bare, `|`-separated
        if match:
            groups[match.group(1)] = {o.strip() for o in match.group(2).split("|")}
    assert {"algo/collector", "algo/update", "logger"} <= set(groups), groups
    for group, listed in groups.items():
        on_disk = {p.stem for p in (ROOT / "conf" / group).glob("*.yaml")}
        assert listed == on_disk, (
            f"docs/config.md lists {sorted(listed)} for conf/{group}/, which holds {sorted(on_disk)}"
        )
