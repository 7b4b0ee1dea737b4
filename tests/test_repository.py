"""The repository as a product: what the docs, the configs and the code's comments tell a reader holds today.
Every path of ours they name exists (files moved in a reorganization leave such references behind), the
config layout in docs/config.md lists each group's files, and every command line they show composes."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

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


# ------------------------------------------------------------------------------ documented commands

COMMAND = re.compile(r"python -m leggedrl\.(train|evaluate|play|view|export|sim2sim)\b([^`\n#]*)")
PLACEHOLDER = re.compile(r"\S*<[^>]*>\S*|\S*\.\.\.\S*")  # checkpoint=logs/a1_rough/<date>, robot=...
# written to be refused: docs/config.md shows the typed schema rejecting them
REFUSED_ON_PURPOSE = {"num_envs=abc", "env.physics.integrator=rk9"}
# records of runs from before an option was renamed: the command as it ran (docs/results.md gives the new name)
RENAMED_SINCE = {"algo.update.cuda_graph=true": "algo/update=cuda_graph"}


def commands_in(text: str) -> list[tuple[str, list[str]]]:
    """(command, Hydra overrides) of every `python -m leggedrl.<command> ...` in `text`: lines continued with
    `\\` joined, placeholders and optional `[key=value]` left out, a sweep's `a=1,2` kept at its first value
    (compose takes no sweeps), up to the first word that is not an override."""
    import shlex

    found = []
    for command, rest in COMMAND.findall(text.replace("\\\n", " ")):
        args = iter(shlex.split(PLACEHOLDER.sub("", rest)))
        overrides = []
        for arg in args:
            if arg in ("--cfg", "-c"):  # Hydra's own flags: --cfg job prints the config
                next(args, None)
            if arg.startswith(("-", "[")):  # -m (multirun), an optional [key=value]
                continue
            if "=" not in arg:  # the end of the overrides: prose, `|` between alternatives
                break
            key, _, value = arg.partition("=")
            if "," in value and not value.startswith(("[", "{", "'", '"')):
                arg = f"{key}={value.split(',')[0]}"
            overrides.append(arg)
        found.append((command, overrides))
    return found


def documented_commands() -> list[tuple[str, str, list[str]]]:
    """(file, command, overrides) of the command lines in the README, the docs and the configs' comments."""
    files = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")), *sorted((ROOT / "conf").rglob("*.yaml"))]
    return [(str(f.relative_to(ROOT)), *found) for f in files for found in commands_in(f.read_text())]


@pytest.mark.slow  # ~25 s: about a hundred compositions
def test_every_documented_command_line_composes():
    """Each command line the docs show composes with today's configs (a renamed key or group in the docs is a
    reader's first error); the ones written to be refused are refused."""
    from hydra import compose, initialize_config_dir

    import leggedrl.runtime.config  # noqa: F401  (registers the typed schemas)
    import leggedrl.train  # noqa: F401  (registers the path_safe resolver)

    commands = documented_commands()
    assert len(commands) > 50  # the README and docs show about a hundred
    distinct = {(command, tuple(overrides)): file for file, command, overrides in reversed(commands)}
    failed, refused = [], set()
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        for (command, overrides), file in distinct.items():
            if any(o in RENAMED_SINCE for o in overrides):
                continue
            try:
                compose(command, overrides=overrides)
            except Exception as error:  # noqa: BLE001  (any composition error is the finding)
                if set(overrides) & REFUSED_ON_PURPOSE:
                    refused |= set(overrides) & REFUSED_ON_PURPOSE
                else:
                    failed.append(f"{file}: python -m leggedrl.{command} {' '.join(overrides)}\n    {error}")
    assert not failed, "documented commands that no longer compose:\n" + "\n".join(failed)
    assert refused == REFUSED_ON_PURPOSE


def test_the_command_extraction_reads_continued_lines_placeholders_sweeps_and_flags():
    text = """
    python -m leggedrl.train -m seed=1,2 robot=a1 \\
        terrain=rough [resume=<a run>] max_iterations=5 ...   # a sweep, continued
    `python -m leggedrl.play checkpoint=logs/a1/<date> command=[0.5,0,0] tile=[1,2]`
    python -m leggedrl.train --cfg job robot=anymal_c prints | the config
    """
    assert commands_in(text) == [
        ("train", ["seed=1", "robot=a1", "terrain=rough", "max_iterations=5"]),
        ("play", ["command=[0.5,0,0]", "tile=[1,2]"]),
        ("train", ["robot=anymal_c"]),
    ]
