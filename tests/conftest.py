"""Shared fixtures: a small CPU env (Warp's CPU backend) built once per session."""

from __future__ import annotations

import collections
import importlib.util
import os
from pathlib import Path

# before anything imports mujoco, which picks its GL backend then: offscreen rendering in-process where EGL loads
# (with MUJOCO_GL=egl and no libEGL, `import mujoco` fails and every test importing torchrl with it)
from leggedrl.tools.headless_gl import prefer_egl

prefer_egl()

import pytest  # noqa: E402
import torch  # noqa: E402
from hydra import compose, initialize_config_dir  # noqa: E402

import leggedrl.runtime.config  # noqa: E402, F401  (registers train_schema, the schema conf/train.yaml names)
from leggedrl.envs import hfield_contacts  # noqa: E402

# MJWarp's heightfield contacts are chosen once per process: the default's for the whole session, whichever test
# builds the first env (a shipped policy trained before the choice existed would otherwise set MJWarp's own)
hfield_contacts.configure("drop")

os.environ.setdefault("WANDB_MODE", "disabled")
CONF = str(Path(__file__).resolve().parents[1] / "conf")


# The smallest terrains with the curriculum: 2 levels x 5 columns of the rough mix (every type), and 2 levels of
# stairs up, each with a 2 m border
TINY_ROUGH = (
    "terrain=rough",
    "terrain.num_rows=2",
    "terrain.num_cols=5",
    "terrain.border_size=2.0",
    "terrain.level_range=[0,1]",
    "terrain.max_init_level=1",
)
TINY_STAIRS = ("terrain=stairs_up", "terrain.num_rows=2", "terrain.num_cols=1", *TINY_ROUGH[3:])

# The two step types of the rough mix (legged_gym's stairs and discrete obstacles), half the columns each: terrain
# generation's arguments for tests that need step edges rather than a whole env
STAIRS_AND_OBSTACLES = {
    "stairs": {"fn": "stairs", "proportion": 0.5, "sign": -1, "step_width_m": 0.3, "step_height_base_m": 0.05,
               "step_height_per_difficulty": 0.18},
    "obstacles": {"fn": "discrete_obstacles", "proportion": 0.5, "num_rects": 20, "height_base_m": 0.05,
                  "height_per_difficulty": 0.2},
}  # fmt: skip

# Fixed MJWarp buffers for the tests (the default, auto, probes every env it builds: seconds on the CPU);
# tests/envs/test_env.py checks the probe itself.
TEST_BUFFERS = ("env.buffers.nconmax=32", "env.buffers.njmax=192")


def subprocess_env(**extra: str) -> dict[str, str]:
    """This process's environment for a child Python that imports the checkout: the repository root ahead of the
    caller's PYTHONPATH, which it keeps (the GPU host's dependencies are only on that path)."""
    root = str(Path(__file__).resolve().parents[1])
    path = os.pathsep.join(p for p in (root, os.environ.get("PYTHONPATH", "")) if p)
    return {**os.environ, **extra, "PYTHONPATH": path}


def load_script(path: Path):
    """A script of benchmarks/ or scripts/ as a module (neither folder is a package)."""
    spec = importlib.util.spec_from_file_location(path.stem, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def compose_cfg(*overrides: str):
    pinned = [o for o in TEST_BUFFERS if not any(x.startswith(o.split("=")[0]) for x in overrides)]
    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        return compose("train", overrides=[*pinned, *overrides])


def train_until_logged(run: Path, args: list[str], text: str, preexec_fn=None, timeout_s: float = 400):
    """`python -m leggedrl.train ARGS hydra.run.dir=RUN` as a subprocess (stdout and stderr in its pipe), returned
    once RUN/train.log holds `text`; fails with the command's output if it ends or the time runs out first."""
    import subprocess
    import sys
    import time

    root = Path(__file__).resolve().parents[1]
    proc = subprocess.Popen([sys.executable, "-m", "leggedrl.train", *args, f"hydra.run.dir={run}"], cwd=root,
                            env=subprocess_env(), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, preexec_fn=preexec_fn)  # fmt: skip
    log = run / "train.log"
    deadline = time.monotonic() + timeout_s
    while not (log.exists() and text in log.read_text()):
        assert proc.poll() is None and time.monotonic() < deadline, proc.stdout.read() if proc.poll() else "timeout"
        time.sleep(0.5)
    return proc


def count_host_reads(fn) -> int:
    """Tensor -> Python conversions (on CUDA, each blocks until the GPU is done) while fn runs."""
    calls = collections.Counter()
    names = ("__bool__", "item", "tolist", "nonzero", "__int__", "__float__", "numpy")
    originals = {name: getattr(torch.Tensor, name) for name in names}

    def counting(name):
        def wrapper(self, *args, **kwargs):
            calls[name] += 1
            return originals[name](self, *args, **kwargs)

        return wrapper

    try:
        for name in names:
            setattr(torch.Tensor, name, counting(name))
        fn()
    finally:
        for name, original in originals.items():
            setattr(torch.Tensor, name, original)
    return sum(calls.values())


@pytest.fixture(scope="session")
def cfg():
    return compose_cfg("device=cpu", "num_envs=4")


@pytest.fixture(scope="session")
def env(cfg):
    """A bare LeggedEnv (no transforms) with 4 worlds; tests reset it as they need."""
    from leggedrl.runtime.build import make_env

    return make_env(cfg, torch.device("cpu"), noise=False).base_env


def pytest_collection_modifyitems(config, items):
    if torch.cuda.is_available():
        return
    skip = pytest.mark.skip(reason="needs a CUDA device")
    for item in items:
        if "gpu" in item.keywords:
            item.add_marker(skip)


def pytest_runtest_logreport(report):
    """With TEST_FAILURES_FILE set, each failure's report is appended to that file as it happens: a GPU call's time
    box can stop pytest before its summary, which is where the failures' messages would otherwise be printed."""
    path = os.environ.get("TEST_FAILURES_FILE")
    if path and report.failed:
        with open(path, "a") as f:
            f.write(f"FAILED {report.nodeid} ({report.when})\n{report.longreprtext}\n\n")
