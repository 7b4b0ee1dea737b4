"""Checkpoints: everything needed to resume a run exactly, written atomically, found and checked on resume.

A checkpoint is one `model_<iteration>.pt` file (torch.save of a dict: networks, optimizer, LR schedule,
random streams, the terrain levels and the run's config), the layout rsl_rl uses and the one that
play/export/evaluate and the shipped policies read. `torchrl.checkpoint` writes each checkpoint as a
directory or archive with a manifest instead, so its `Checkpoint`/`CheckpointRotation` (and its
`resume_config`, which reads that manifest) do not apply to these files; what does carry over is used:
`GlobalRNGState` for the process-wide random streams and `CheckpointError` for unreadable files.

Writing goes to a temporary file in the same directory, renamed over the target (`os.replace` is atomic
on POSIX), so a crash mid-write never leaves a truncated checkpoint under a checkpoint's name.

Resuming (docs/training.md): `resume=` takes a file, a run directory (its newest readable checkpoint) or
`latest` (the newest run directory of this run name). Before anything is built the checkpoint's saved
config is compared with this run's: a different robot, observation layout, network shape or action space
is an error naming both values, unless `resume_config=checkpoint` continues with the checkpoint's config.
"""

from __future__ import annotations

import logging
import os
import pickle
import tempfile
import zipfile
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import torch
from omegaconf import DictConfig, OmegaConf
from torchrl.checkpoint import CheckpointError, GlobalRNGState

log = logging.getLogger(__name__)

LATEST = "latest"
RESUME_CONFIGS = ("composed", "checkpoint")  # resume_config: this command line's config | the checkpoint's
# Config entries that must match between a checkpoint and the run resuming it: each decides what the
# saved weights mean (which robot, which observation entries, which network shapes, which joints).
MUST_MATCH = {
    "robot.name": "robot",
    "robot.default_joint_angles": "action space (the robot's joints, in action order)",
    "env.height_scan": "observation layout (terrain height scan)",
    "algo.actor.hidden_dims": "actor network shape",
    "algo.actor.activation": "actor activation",
    "algo.critic.hidden_dims": "critic network shape",
    "algo.critic.activation": "critic activation",
    "algo.policy": "policy memory (none, LSTM or GRU; its size)",
}
_UNREADABLE = (RuntimeError, EOFError, OSError, pickle.UnpicklingError, zipfile.BadZipFile, ValueError)


# ---------------------------------------------------------------------------------------------- RNG


def rng_state() -> dict[str, Any]:
    """Python, NumPy, torch CPU (and initialised CUDA) random streams, via torchrl's GlobalRNGState."""
    return GlobalRNGState().state_dict()


def set_rng_state(state: dict[str, Any]) -> None:
    """Restore `rng_state()`'s streams. A CUDA stream saved on a GPU is skipped on a machine without one
    (GlobalRNGState would refuse it): the CPU run continues from the same Python/NumPy/torch streams."""
    state = _current_rng_keys(state)
    if "torch_cuda" in state and not torch.cuda.is_available():
        log.info("the checkpoint's CUDA random stream is not restored: no CUDA device here")
        state = {k: v for k, v in state.items() if k != "torch_cuda"}
    GlobalRNGState().load_state_dict(state)


def fit_generator_states(state: Mapping[str, Any], generators: Mapping[str, torch.Generator]) -> dict[str, Any]:
    """The checkpoint with each of `generators`' saved states where it fits that generator; a state saved by a
    generator of another kind of device (a CUDA generator's is 16 bytes, a CPU one's 5,056: a run trained on a GPU
    resumed on a laptop, or the reverse) is replaced by the generator's own, freshly seeded one, with a warning. The
    networks, the optimizer, the learning rate and the curriculum's levels still resume; those random streams start
    afresh, where a continuation on another device could not be exact anyway."""
    fitted = dict(state)
    for key, generator in generators.items():
        saved, own = state.get(key), generator.get_state()
        if torch.is_tensor(saved) and saved.numel() != own.numel():
            log.warning(
                "the checkpoint's %s was saved on another kind of device (%d bytes; this run's %s generator holds "
                "%d): it starts afresh from this run's seed",
                key, saved.numel(), generator.device.type, own.numel(),
            )  # fmt: skip
            fitted[key] = own
    return fitted


def _current_rng_keys(state: Mapping[str, Any]) -> dict[str, Any]:
    """Checkpoints written before GlobalRNGState named the torch streams "torch" and "cuda"."""
    renamed = {"torch": "torch_cpu", "cuda": "torch_cuda"}
    return {renamed.get(k, k): v for k, v in state.items()}


# ---------------------------------------------------------------------------------------------- files


def save_atomic(obj: Any, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            torch.save(obj, f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def checkpoints_of(run_dir: Path) -> list[Path]:
    """The `model_<iteration>.pt` files of a run directory, oldest iteration first."""
    found = [p for p in Path(run_dir).glob("model_*.pt") if p.stem.split("_", 1)[1].isdigit()]
    return sorted(found, key=lambda p: int(p.stem.split("_", 1)[1]))


def resolve_checkpoint(path: str | Path) -> Path:
    """A checkpoint file, or the newest `model_*.pt` of a run directory."""
    path = Path(path)
    if path.is_dir():
        found = checkpoints_of(path)
        if not found:
            raise FileNotFoundError(f"no model_<iteration>.pt checkpoint in {path}")
        return found[-1]
    if not path.exists():
        raise FileNotFoundError(f"checkpoint {path} does not exist")
    return path


def load(path: str | Path, map_location=None) -> dict[str, Any]:
    """The checkpoint at `path` (a file, or a run directory's newest); an unreadable file is a
    CheckpointError that names it (torch's own error for a truncated file names no file)."""
    path = resolve_checkpoint(path)
    try:
        state = torch.load(path, map_location=map_location, weights_only=False)
    except _UNREADABLE as err:
        raise CheckpointError(f"checkpoint {path} cannot be read (truncated or corrupt?): {err}") from err
    if not isinstance(state, dict) or "iteration" not in state:
        raise CheckpointError(f"{path} is not a leggedrl training checkpoint (no 'iteration' entry)")
    return state


# ---------------------------------------------------------------------------------------------- resume


def find_resume(spec: str | Path, log_root: str | Path, run_name: str, exclude: Path | None = None) -> Path:
    """The file or run directory `resume=` names; `latest` is the newest run directory (by name: the
    default names are timestamps) of `log_root/run_name` that holds a checkpoint, other than `exclude`
    (this run's own, fresh directory). Raises FileNotFoundError naming what was looked for."""
    if str(spec) != LATEST:
        path = Path(spec).expanduser()
        if not path.exists():
            raise FileNotFoundError(f"resume={spec}: no such checkpoint file or run directory")
        if path.is_dir() and not checkpoints_of(path):
            raise FileNotFoundError(f"resume={spec}: the directory holds no model_<iteration>.pt checkpoint")
        return path
    runs = Path(log_root) / run_name
    skip = exclude.resolve() if exclude is not None else None
    candidates = sorted(
        d for d in (runs.iterdir() if runs.is_dir() else ()) if d.is_dir() and d.resolve() != skip and checkpoints_of(d)
    )
    if not candidates:
        raise FileNotFoundError(f"resume=latest: no run directory with a checkpoint under {runs}")
    return candidates[-1]


def load_for_resume(path: Path, map_location="cpu") -> tuple[Path, dict[str, Any]]:
    """(file, state) of the checkpoint to resume from. A run directory gives its newest readable
    checkpoint: an unreadable newest one (a copy cut short, a full disk) is named in a warning and the
    previous one is taken. A file given by name must be readable."""
    if not path.is_dir():
        return path, load(path, map_location)
    errors = []
    for candidate in reversed(checkpoints_of(path)):
        try:
            state = load(candidate, map_location)
        except CheckpointError as err:
            log.warning("%s; falling back to the previous checkpoint", err)
            errors.append(str(err))
            continue
        return candidate, state
    raise CheckpointError(f"no readable checkpoint in {path}: " + "; ".join(errors))


def resume_overrides() -> tuple[list[str], set[str]]:
    """This Hydra run's command-line overrides and the config groups it has (empty outside Hydra)."""
    from hydra.core.hydra_config import HydraConfig

    if not HydraConfig.initialized():
        return [], set()
    hydra_cfg = HydraConfig.get()
    return list(hydra_cfg.overrides.task), set(hydra_cfg.runtime.choices)


def resume(
    cfg: DictConfig,
    run_dir: Path,
    check: Callable[[Path, Mapping[str, Any]], None],
    story_group: str | None = None,
) -> tuple[DictConfig, Path, dict[str, Any]]:
    """`cfg.resume`'s checkpoint, found, read and `check`ed (which raises where it belongs to another kind of run):
    (the config the resumed run uses, the file, its state). `story_group`: a config group that chose which kind of
    run this is (`distill`), so neither an override to apply nor a choice to compare."""
    found = find_resume(cfg.resume, cfg.get("log_root", "logs"), cfg.run_name, exclude=run_dir)
    path, state = load_for_resume(found)
    check(path, state)
    overrides, groups = resume_overrides()
    if story_group is not None:
        overrides = [o for o in overrides if o.lstrip("+").partition("=")[0] != story_group]
        groups = groups - {story_group}
    cfg = config_for_resume(cfg, state, path, overrides, groups)
    log.info("resuming from %s (iteration %d)", path, int(state["iteration"]))
    return cfg, path, state


def config_for_resume(
    cfg: DictConfig,
    state: Mapping[str, Any],
    path: Path,
    overrides: Sequence[str] = (),
    groups: set[str] | frozenset[str] = frozenset(),
) -> DictConfig:
    """The config the resumed run uses, checked against the checkpoint.

    `resume_config=composed` (default): this command line's config, which must match the checkpoint in
    every MUST_MATCH entry. `resume_config=checkpoint`: the checkpoint's own config (as TorchRL's
    `torchrl.checkpoint.resume_config`) with this command line's `key=value` overrides on top; of the
    config-group choices only `logger=` applies (the others would re-compose robot/terrain/algo parts
    the checkpoint's config already fixes, so they are refused).
    """
    mode = cfg.get("resume_config", "composed")
    if mode not in RESUME_CONFIGS:
        raise ValueError(f"resume_config={mode!r} is not one of {RESUME_CONFIGS}")
    if mode == "checkpoint":
        cfg = _checkpoint_config(cfg, state, path, overrides, groups)
    check_compatible(state.get("config") or {}, OmegaConf.to_container(cfg, resolve=True), path)
    return cfg


def check_compatible(saved: Mapping[str, Any], current: Mapping[str, Any], path: Path) -> None:
    """A ValueError naming each MUST_MATCH entry where the checkpoint's config and this run's differ."""
    saved_cfg, current_cfg = OmegaConf.create(dict(saved)), OmegaConf.create(dict(current))
    # a checkpoint from before an entry existed has nothing to compare for it
    mismatches = config_mismatches(saved_cfg, current_cfg, MUST_MATCH, "checkpoint", skip_unsaved=True)
    if mismatches:
        raise ValueError(
            f"checkpoint {path} does not fit this run:\n"
            + "\n".join(mismatches)
            + "\nchoose the checkpoint's options on the command line, or pass resume_config=checkpoint "
            "to continue with the checkpoint's own config"
        )


def config_mismatches(
    saved: DictConfig, current: DictConfig, entries: Mapping[str, str], saved_name: str, skip_unsaved: bool = False
) -> list[str]:
    """A line per entry of `entries` ({key: what it is}) where the saved config and this run's differ;
    `skip_unsaved`: an entry the saved config lacks is not compared."""
    mismatches = []
    for key, what in entries.items():
        old, new = OmegaConf.select(saved, key), OmegaConf.select(current, key)
        if skip_unsaved and old is None:
            continue
        old, new = _plain(old), _plain(new)
        if key == "robot.default_joint_angles":  # the joint names in action order; the angles may be retuned
            old, new = list(old or {}), list(new or {})
        if old != new:
            mismatches.append(f"  {what} ({key}): {saved_name} {old!r}, this run {new!r}")
    return mismatches


def _plain(value: Any) -> Any:
    return OmegaConf.to_container(value, resolve=True) if OmegaConf.is_config(value) else value


def _checkpoint_config(
    cfg: DictConfig, state: Mapping[str, Any], path: Path, overrides: Sequence[str], groups
) -> DictConfig:
    # the unresolved config lets an override of e.g. num_envs reach every entry that interpolates it
    saved = state.get("config_unresolved")
    if saved is None:
        log.warning(
            "checkpoint %s holds only the resolved config: an override reaches the entry it names, "
            "not the entries that were interpolated from it",
            path,
        )
        saved = state.get("config")
    if not saved:
        raise ValueError(f"resume_config=checkpoint: checkpoint {path} holds no config")
    base = OmegaConf.create(saved)
    dotlist = []
    for override in overrides:
        key, sep, value = override.partition("=")
        key = key.lstrip("+")
        if key.startswith("hydra"):
            continue
        if key.startswith("~") or not sep:
            raise ValueError(f"resume_config=checkpoint: the override {override!r} cannot apply to a saved config")
        if key == "logger":  # the one group a resumed run may change: where its metrics go
            base.logger = cfg.logger
        elif key in groups or "/" in key or "@" in key:
            raise ValueError(
                f"resume_config=checkpoint keeps the checkpoint's config groups: drop {override!r}, "
                "or resume with resume_config=composed"
            )
        else:
            dotlist.append(f"{key}={value}")
    if dotlist:
        base = OmegaConf.merge(base, OmegaConf.from_dotlist(dotlist))
    log.info("resume_config=checkpoint: continuing with the config saved in %s", path)
    return base
