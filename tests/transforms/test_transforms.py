"""The observation-noise transform on the leggedrl env and on a plain (non-leggedrl) TorchRL env."""

from __future__ import annotations

import pytest
import torch
from tensordict import TensorDict
from torchrl.data import Composite, Unbounded
from torchrl.envs import EnvBase, TransformedEnv
from torchrl.envs.utils import check_env_specs

from leggedrl.envs.observations import per_element
from leggedrl.transforms import UniformObservationNoise


class ConstantEnv(EnvBase):
    """A minimal batched TorchRL env whose observation is always 1 (so any change is noise)."""

    def __init__(self, n=64, d=5):
        super().__init__(batch_size=torch.Size([n]))
        self.n, self.d = n, d
        self.observation_spec = Composite(observation=Unbounded((n, d)), shape=(n,))
        self.action_spec = Unbounded((n, 1))
        self.reward_spec = Unbounded((n, 1))

    def _obs(self):
        return TensorDict(
            {"observation": torch.ones(self.n, self.d), "done": torch.zeros(self.n, 1, dtype=torch.bool)},
            self.batch_size,
        )

    def _reset(self, td=None, **kw):
        return self._obs()

    def _step(self, td):
        out = self._obs()
        out["reward"] = torch.zeros(self.n, 1)
        return out

    def _set_seed(self, seed):
        pass


def test_noise_on_a_plain_torchrl_env_is_bounded_per_element_and_on_reset_too():
    scale = torch.tensor([0.0, 0.1, 0.5, 1.0, 2.0])
    env = TransformedEnv(ConstantEnv(), UniformObservationNoise(scale))
    check_env_specs(env)
    reset_obs = env.reset()["observation"]
    step_obs = env.rand_step(env.reset())["next", "observation"]
    for obs in (reset_obs, step_obs):
        dev = (obs - 1.0).abs()
        assert torch.all(dev <= scale + 1e-6)
        assert torch.all(dev[:, 0] == 0)  # zero scale: untouched
        assert dev[:, 4].max() > 1.0  # uses the range (64 samples of U(-2, 2))
    # uniform: mean ~ 0, std ~ scale / sqrt(3)
    samples = torch.cat([env.rand_step(env.reset())["next", "observation"] for _ in range(20)]) - 1.0
    assert samples[:, 4].std().item() == pytest.approx(2.0 / 3**0.5, rel=0.1)


def test_noise_can_be_switched_off_and_ignores_eval_mode():
    noise = UniformObservationNoise(0.5)
    env = TransformedEnv(ConstantEnv(), noise)  # TransformedEnv puts transforms in eval mode
    assert not noise.training
    assert not torch.all(env.reset()["observation"] == 1.0)
    noise.set_enabled(False)
    assert torch.all(env.reset()["observation"] == 1.0)


def test_wrong_scale_size_and_negative_scale_are_errors():
    with pytest.raises(ValueError, match=">= 0"):
        UniformObservationNoise(torch.tensor([-0.1]))
    env = TransformedEnv(ConstantEnv(d=5), UniformObservationNoise(torch.ones(3)))
    with pytest.raises(ValueError, match="3 elements"):
        env.reset()


def test_noise_on_the_legged_env_uses_the_layout_scales(env, cfg):
    scales = per_element(env.obs_layout, {k: v for k, v in cfg.noise.scales.items() if k in env.obs_layout})
    assert scales.shape == (48,)
    torch.testing.assert_close(scales[0:3], torch.full((3,), 0.2))
    torch.testing.assert_close(scales[9:12], torch.zeros(3))  # commands are not noised
    noisy = TransformedEnv(env, UniformObservationNoise(scales))
    td = noisy.reset()
    clean = env.obs_buf  # the env's own (pre-noise) observation of the same reset
    diff = td["observation"] - clean
    assert torch.all(diff.abs() <= scales + 1e-6)
    assert torch.any(diff[:, 24:36] != 0)
    assert torch.all(diff[:, 36:48] == 0)
