"""Height-scan dropout (leggedrl/transforms/dropout.py): which elements it replaces, how often, from which
generator, and where the config puts it in the leggedrl env (after the noise, only on the scan)."""

from __future__ import annotations

import pytest
import torch
from conftest import TINY_ROUGH, compose_cfg
from tensordict import TensorDict

from leggedrl.runtime.build import make_env
from leggedrl.transforms import ObservationDropout, UniformObservationNoise

SCAN = slice(2, 8)


def dropped(probability: float, seed: int = 0, rows: int = 500) -> tuple[torch.Tensor, torch.Tensor]:
    obs = torch.arange(1.0, 11.0).repeat(rows, 1)  # no element equals the fill value -1
    dropout = ObservationDropout(probability, SCAN, fill_value=-1.0, generator=torch.Generator().manual_seed(seed))
    return obs, dropout(TensorDict({"observation": obs}, batch_size=[rows]))["observation"]


def test_only_the_slice_is_replaced_by_the_fill_value_at_the_given_rate():
    obs, out = dropped(0.3)
    outside = torch.ones(10, dtype=torch.bool)
    outside[SCAN] = False
    assert torch.equal(out[:, outside], obs[:, outside])
    scan, kept = out[:, SCAN], out[:, SCAN] == obs[:, SCAN]
    assert torch.all(kept | (scan == -1.0))
    assert 0.25 < (scan == -1.0).float().mean() < 0.35  # 3000 draws at 0.3
    assert torch.equal(dropped(0.0)[1], obs) and torch.all(dropped(1.0)[1][:, SCAN] == -1.0)


def test_the_draws_come_from_the_given_generator():
    assert torch.equal(dropped(0.3, seed=1)[1], dropped(0.3, seed=1)[1])
    assert not torch.equal(dropped(0.3, seed=1)[1], dropped(0.3, seed=2)[1])


def test_a_probability_outside_zero_one_is_refused():
    with pytest.raises(ValueError, match=r"probability=1.5 is invalid: it must be in \[0, 1\]"):
        ObservationDropout(1.5, SCAN)


def test_the_env_drops_scan_points_after_the_noise_and_evaluation_leaves_it_out():
    cfg = compose_cfg(
        "device=cpu", "num_envs=4", *TINY_ROUGH, "noise.height_scan_dropout.probability=1.0",
        "noise.height_scan_dropout.value=3.0",
    )  # fmt: skip
    env = make_env(cfg, torch.device("cpu"))
    noise = env.transform[0]
    assert isinstance(noise[0], UniformObservationNoise) and isinstance(noise[1], ObservationDropout)
    where = env.base_env.obs_layout["height_scan"]
    for td in (env.reset(), env.rand_step(env.reset())["next"]):
        obs = td["observation"]
        assert torch.all(obs[:, where] == 3.0) and not torch.any(obs[:, : where.start] == 3.0)
    assert not torch.any(make_env(cfg, torch.device("cpu"), noise=False).reset()["observation"][:, where] == 3.0)


def test_a_blind_env_has_nothing_to_drop():
    env = make_env(compose_cfg("device=cpu", "num_envs=2", "noise.height_scan_dropout.probability=0.5"), "cpu")
    assert isinstance(env.transform[0], UniformObservationNoise)
