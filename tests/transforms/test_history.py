"""The observation-history transform on a plain TorchRL env (a counter per env) and on the leggedrl env."""

from __future__ import annotations

import pytest
import torch
from conftest import compose_cfg
from tensordict import TensorDict
from torchrl.data import Bounded, Composite, Unbounded
from torchrl.envs import EnvBase, TransformedEnv
from torchrl.envs.utils import check_env_specs

from leggedrl.runtime.build import make_env, make_training_graph, observation_history
from leggedrl.transforms import ObservationHistory


class CounterEnv(EnvBase):
    """n envs; env i's observation is [c_i, 10 c_i] where c_i counts its steps since its last reset."""

    def __init__(self, n=3):
        super().__init__(batch_size=torch.Size([n]))
        self.n = n
        self.count = torch.zeros(n)
        self.observation_spec = Composite(observation=Unbounded((n, 2)), shape=(n,))
        self.action_spec = Unbounded((n, 1))
        self.reward_spec = Unbounded((n, 1))

    def _obs(self):
        return TensorDict(
            {
                "observation": torch.stack([self.count, 10 * self.count], dim=-1),
                "done": torch.zeros(self.n, 1, dtype=torch.bool),
                "terminated": torch.zeros(self.n, 1, dtype=torch.bool),
            },
            self.batch_size,
        )

    def _reset(self, td=None, **kw):
        mask = None if td is None else td.get("_reset", None)
        keep = torch.zeros(self.n) if mask is None else (~mask.view(-1)).float()
        self.count *= keep  # a partial reset: the others keep counting (and report their current state)
        return self._obs()

    def _step(self, td):
        self.count += 1
        out = self._obs()
        out["reward"] = torch.zeros(self.n, 1)
        return out

    def _set_seed(self, seed):
        pass


def frames(obs: torch.Tensor, length: int) -> torch.Tensor:
    """(n, length * 2) -> the counters of the stacked frames, oldest first."""
    return obs.view(obs.shape[0], length, 2)[..., 0]


def test_keeps_the_last_n_observations_newest_last():
    env = TransformedEnv(CounterEnv(), ObservationHistory(3))
    td = env.reset()
    assert td["observation"].shape == (3, 6)
    assert torch.equal(frames(td["observation"], 3), torch.zeros(3, 3))  # filled with the first observation
    for _ in range(4):
        td = env.rand_step(td)["next"]
    assert torch.equal(frames(td["observation"], 3), torch.tensor([[2.0, 3, 4]] * 3))
    assert torch.equal(td["observation"][0], torch.tensor([2.0, 20, 3, 30, 4, 40]))  # frames flattened whole


def test_a_partial_reset_fills_only_the_reset_envs_with_their_first_observation():
    env = TransformedEnv(CounterEnv(), ObservationHistory(3))
    td = env.reset()
    for _ in range(3):
        td = env.rand_step(td)["next"]
    td["_reset"] = torch.tensor([[True], [False], [True]])
    td = env.reset(td)  # TorchRL keeps the input's entries for the envs that are not reset
    assert torch.equal(frames(td["observation"], 3), torch.tensor([[0.0, 0, 0], [1, 2, 3], [0, 0, 0]]))
    td = env.rand_step(td)["next"]
    assert torch.equal(frames(td["observation"], 3), torch.tensor([[0.0, 0, 1], [2, 3, 4], [0, 0, 1]]))


def test_spec_and_check_env_specs():
    env = TransformedEnv(CounterEnv(), ObservationHistory(4))
    assert env.observation_spec["observation"].shape == (3, 8)
    check_env_specs(env)


def test_a_bounded_observation_keeps_its_bounds_per_frame():
    transform = ObservationHistory(2)
    spec = Composite(observation=Bounded(low=torch.tensor([-1.0, 0.0]), high=torch.tensor([1.0, 5.0]), shape=(2,)))
    out = transform.transform_observation_spec(spec)["observation"]
    assert isinstance(out, Bounded) and out.shape == (4,)
    assert torch.equal(out.space.low, torch.tensor([-1.0, 0.0, -1.0, 0.0]))
    assert torch.equal(out.space.high, torch.tensor([1.0, 5.0, 1.0, 5.0]))


def test_the_buffer_is_written_in_place_after_the_first_reset():
    transform = ObservationHistory(2)
    env = TransformedEnv(CounterEnv(), transform)
    td = env.reset()
    ptr = transform._history_0.data_ptr()
    for _ in range(3):
        td = env.rand_step(td)["next"]
    env.reset(TensorDict({"_reset": torch.tensor([True, False, False])}, batch_size=[3]))
    assert transform._history_0.data_ptr() == ptr


@pytest.mark.parametrize("length", [0, -2, 1.5, True])
def test_a_bad_length_is_an_error_naming_it(length):
    with pytest.raises(ValueError, match="length"):
        ObservationHistory(length)


def test_obs_history_1_is_no_transform_and_a_bad_value_names_the_key():
    assert observation_history(None, 1) is None
    with pytest.raises(ValueError, match="obs_history=0"):
        observation_history(None, 0)


def test_on_the_legged_env_the_models_take_the_history():
    cfg = compose_cfg("device=cpu", "num_envs=2", "obs_history=3", "noise.enabled=false")
    env = make_env(cfg, torch.device("cpu"))
    assert env.observation_spec["observation"].shape == (2, 3 * 48)
    check_env_specs(env)
    td = env.reset()
    first = env.base_env.obs_buf.clone()
    assert torch.equal(td["observation"], first.repeat(1, 3))
    graph = make_training_graph(cfg, env, torch.device("cpu"))
    td = env.step(graph.actor(td))["next"]
    stacked = td["observation"].view(2, 3, 48)
    assert torch.equal(stacked[:, :2], first.unsqueeze(1).expand(2, 2, 48))
    assert torch.equal(stacked[:, 2], env.base_env.obs_buf)  # newest last


def test_one_training_iteration_with_a_history(tmp_path):
    from test_train import TINY

    from leggedrl.train import train

    metrics = train(compose_cfg(*TINY, "max_iterations=1", "logger=none", "obs_history=3"), tmp_path)
    assert metrics["Perf/collection_fps"] > 0 and (tmp_path / "model_1.pt").exists()
