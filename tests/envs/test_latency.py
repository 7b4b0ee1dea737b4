"""Action and observation latency in the env step: fixed delays act exactly d substeps / steps late, a partial
reset restarts only the reset worlds' delay lines, and zero latency (the default) is today's step bit for bit."""

from __future__ import annotations

import pytest
import torch
from conftest import compose_cfg
from tensordict import TensorDict

from leggedrl.envs.latency import DelayLine, delay_range, make_delays
from leggedrl.envs.observations import write_observation
from leggedrl.runtime.build import make_env

CPU = torch.device("cpu")
# no pushes (they change qvel after the observation is written) and no observation noise (bare env)
NOMINAL = ("device=cpu", "num_envs=2", "env.domain_rand.push_robots=false", "env.random_initial_episode_length=false")


def bare_env(*overrides: str):
    return make_env(compose_cfg(*NOMINAL, *overrides), CPU, noise=False).base_env


def actions(env, seed: int, steps: int) -> list[torch.Tensor]:
    g = torch.Generator().manual_seed(seed)
    return [0.5 * torch.randn(env.num_envs, env.num_joints, generator=g) for _ in range(steps)]


def step(env, action: torch.Tensor) -> TensorDict:
    return env.step(TensorDict({"action": action}, batch_size=env.batch_size))["next"]


# ----------------------------------------------------------------------------------------- the delay line


def test_a_delay_line_reads_the_value_pushed_d_pushes_ago_per_world():
    line = DelayLine(0, 3, 2, 1, CPU, torch.Generator())
    line.reset(torch.tensor([True, True]), torch.tensor([[-1.0], [-1.0]]))
    line.delay.copy_(torch.tensor([0, 2]))
    out = torch.empty(2, 1)
    seen = []
    for t in range(4):
        line.push(torch.full((2, 1), float(t)))
        seen.append(line.read_into(out).clone().view(-1).tolist())
    assert seen == [[0, -1], [1, -1], [2, 0], [3, 1]]  # world 1: the reset value until d pushes have passed


def test_delays_are_drawn_uniformly_per_world_and_only_for_the_reset_worlds():
    line = DelayLine(1, 3, 1000, 1, CPU, torch.Generator().manual_seed(0))
    line.reset(torch.ones(1000, dtype=torch.bool), torch.zeros(1000, 1))
    counts = torch.bincount(line.delay, minlength=4)
    assert counts[0] == 0 and all(250 < int(c) < 420 for c in counts[1:])
    before = line.delay.clone()
    mask = torch.arange(1000) < 500
    line.reset(mask, torch.zeros(1000, 1))
    assert torch.equal(line.delay[500:], before[500:])
    assert not torch.equal(line.delay[:500], before[:500])


@pytest.mark.parametrize("value", [[2, 1], [-1, 0], [0.5, 1], [1], "2"])
def test_a_bad_range_is_an_error_naming_the_field(value):
    with pytest.raises(ValueError, match="env.latency.action_delay_steps"):
        delay_range("env.latency.action_delay_steps", value)


def test_zero_latency_builds_nothing_and_unknown_keys_are_errors():
    zero = {"action_delay_steps": [0, 0], "observation_delay_steps": [0, 0]}
    assert make_delays(zero, 2, 12, 48, CPU, torch.Generator()) == (None, None)
    assert make_delays(None, 2, 12, 48, CPU, torch.Generator()) == (None, None)
    with pytest.raises(ValueError, match="action_delay"):
        make_delays({"action_delay": [1, 1]}, 2, 12, 48, CPU, torch.Generator())


# ----------------------------------------------------------------------------------------- in the env


def record_ctrl(env) -> list[torch.Tensor]:
    """The ctrl each physics substep runs with (recorded after the env's own substep hook)."""
    recorded, hook = [], env.sim.before_substep

    def recording():
        hook()
        recorded.append(env.sim.ctrl.clone())

    env.sim.before_substep = recording
    return recorded


@pytest.mark.parametrize("delay", [2, 5])
def test_a_new_joint_target_acts_d_substeps_late_the_previous_one_held(delay):
    env = bare_env(f"env.latency.action_delay_steps=[{delay},{delay}]", "env.decimation=4")
    ctrl = record_ctrl(env)
    env.reset()
    targets = [env.joint_targets.clone()]  # the reset's targets: what is held before the first action
    for action in actions(env, 0, 3):
        step(env, action)
        targets.append(env.joint_targets.clone())
    assert len(ctrl) == 12
    for substep, applied in enumerate(ctrl):
        source = max(0, (substep - delay) // 4 + 1)  # the policy step whose target was current `delay` substeps ago
        torch.testing.assert_close(applied, targets[source], rtol=0, atol=0, msg=f"substep {substep}")


def test_the_observation_is_the_one_of_d_steps_earlier():
    env = bare_env("env.latency.observation_delay_steps=[2,2]")
    seen = [env.reset()["observation"]]
    undelayed = [write_observation(env, torch.empty_like(env.obs_buf)).clone()]
    for action in actions(env, 1, 5):
        seen.append(step(env, action)["observation"])
        undelayed.append(write_observation(env, torch.empty_like(env.obs_buf)).clone())
    for t, obs in enumerate(seen):
        torch.testing.assert_close(obs, undelayed[max(0, t - 2)], rtol=0, atol=0, msg=f"step {t}")


def test_a_partial_reset_restarts_only_the_reset_worlds_delay_lines():
    env = bare_env("env.latency.action_delay_steps=[0,3]", "env.latency.observation_delay_steps=[1,3]")
    env.reset()
    for action in actions(env, 2, 4):
        step(env, action)
    lines = {"action": env.action_delay, "observation": env.observation_delay}
    before = {name: (line.values.clone(), line.delay.clone()) for name, line in lines.items()}
    mask = torch.tensor([[True], [False]])
    out = env.reset(TensorDict({"_reset": mask}, batch_size=env.batch_size))
    for name, line in lines.items():
        values, delay = before[name]
        assert torch.equal(line.values[1], values[1]) and line.delay[1] == delay[1], name  # untouched
        assert torch.all(line.values[0] == line.values[0, :1]), name  # every slot: the reset's value
        assert line.low <= int(line.delay[0]) <= line.high, name
    torch.testing.assert_close(env.action_delay.values[0, 0], env.joint_targets[0], rtol=0, atol=0)
    fresh = write_observation(env, torch.empty_like(env.obs_buf))
    torch.testing.assert_close(out["observation"][0], fresh[0], rtol=0, atol=0)  # the first observation, undelayed
    torch.testing.assert_close(env.observation_delay.values[0, 0], fresh[0], rtol=0, atol=0)


def rollout(env, steps: int = 8) -> list[torch.Tensor]:
    td, out = env.reset(), []
    for action in actions(env, 3, steps):
        td = step(env, action)
        out += [td["observation"], td["reward"], td["done"], env.sim.qpos.clone()]
        done = td["done"]
        if done.any():
            env.reset(TensorDict({"_reset": done}, batch_size=env.batch_size))
    return out


def test_zero_latency_is_the_undelayed_step_bit_for_bit():
    short = ("env.episode_length_s=0.1",)  # resets inside the rollout
    reference = rollout(bare_env(*short))
    # the delay machinery itself with every delay 0 (fixed, so it draws nothing from the env's generator)
    env = bare_env(*short, "env.latency.action_delay_steps=[0,1]", "env.latency.observation_delay_steps=[0,1]")
    for line in (env.action_delay, env.observation_delay):
        line.low = line.high = 0
    for got, want in zip(rollout(env), reference, strict=True):
        assert torch.equal(got, want)


def test_one_training_iteration_with_latency(tmp_path):
    from test_train import TINY

    from leggedrl.train import train

    latency = ("env.latency.action_delay_steps=[0,3]", "env.latency.observation_delay_steps=[0,1]")
    metrics = train(compose_cfg(*TINY, "max_iterations=1", "logger=none", *latency), tmp_path)
    assert metrics["Perf/collection_fps"] > 0 and (tmp_path / "model_1.pt").exists()


@pytest.mark.gpu
@pytest.mark.parametrize("robot", ["a1", "anymal_c"])  # PD servos set per substep; the actuator net's drive
def test_the_captured_rollout_with_latency_and_history_matches_eager(robot):
    from test_gpu import assert_graphed_rollout_matches_eager

    overrides = (
        f"robot={robot}",
        "env.latency.action_delay_steps=[0,6]",
        "env.latency.observation_delay_steps=[0,2]",
        "obs_history=3",
    )
    assert_graphed_rollout_matches_eager(overrides)
