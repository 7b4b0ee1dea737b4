"""Config composition, validation errors, device selection."""

from __future__ import annotations

import pytest
import torch
from conftest import compose_cfg
from hydra.errors import MissingConfigException

from leggedrl.runtime.build import validate
from leggedrl.runtime.utils import resolve_device


def test_default_config_composes_with_the_paper_settings():
    cfg = compose_cfg()
    assert cfg.robot.name == "a1" and cfg.terrain.name == "flat"
    assert cfg.num_envs == 4096 and cfg.num_steps_per_env == 24
    algo = cfg.algo
    assert algo.loss.clip_epsilon == 0.2 and algo.loss.entropy_coeff == 0.01
    assert algo.value_estimator.gamma == 0.99 and algo.value_estimator.lmbda == 0.95
    assert algo["update"].num_epochs == 5 and algo["update"].num_minibatches == 4
    assert algo.lr_scheduler.target_kl == 0.01 and algo.optimizer.lr == 1e-3
    # robot overrides merge into the task's reward scales
    assert cfg.env.rewards.scales.torques == -0.0002 and cfg.env.rewards.scales.tracking_lin_vel == 1.0
    validate(cfg)


def test_rough_terrain_adds_the_height_scan():
    cfg = compose_cfg("terrain=rough")
    assert cfg.env.height_scan.enabled and cfg.terrain.kind == "heightfield"


def test_a_robot_can_set_its_own_height_scan():
    """Cassie: legged_gym's 11 x 11 points (169 observations); it follows the terrain's on/off."""
    from leggedrl.runtime.build import make_env

    env = make_env(
        compose_cfg(
            "device=cpu",
            "num_envs=2",
            "robot=cassie",
            "terrain=rough",
            "terrain.num_rows=2",
            "terrain.num_cols=5",
            "terrain.level_range=[0,1]",
            "terrain.max_init_level=1",
        ),
        torch.device("cpu"),
    )
    assert env.base_env.measured_heights.shape == (2, 121)
    assert env.observation_spec["observation"].shape == (2, 169)
    assert not compose_cfg("robot=cassie", "terrain=flat").env.height_scan.enabled
    assert compose_cfg("robot=a1", "terrain=rough").env.height_scan.x_range == [-0.8, 0.8]


@pytest.mark.parametrize("group", ["robot", "terrain", "algo/collector"])
def test_unknown_group_option_lists_the_available_ones(group):
    with pytest.raises(MissingConfigException) as err:
        compose_cfg(f"{group}=does_not_exist")
    assert "Available options" in str(err.value)


@pytest.mark.parametrize(
    "override, field",
    [("num_envs=0", "num_envs"), ("env.physics.dt=-0.005", "env.physics.dt"), ("max_iterations=0", "max_iterations")],
)
def test_invalid_numbers_name_the_field(override, field):
    with pytest.raises(ValueError, match=field.replace(".", r"\.")):
        validate(compose_cfg(override))


def test_swapping_a_graph_part_from_the_command_line():
    cfg = compose_cfg(
        "algo/collector=torchrl",
        "algo.optimizer._target_=torch.optim.AdamW",
        "algo.value_estimator.timeout_bootstrap=rsl_rl",
    )
    assert cfg.algo.collector._target_ == "torchrl.collectors.Collector"
    assert cfg.algo.optimizer._target_ == "torch.optim.AdamW"


def test_device_selection():
    assert resolve_device("cpu") == torch.device("cpu")
    with pytest.raises(ValueError, match="auto"):
        resolve_device("tpu")
    if not torch.cuda.is_available():
        with pytest.raises(RuntimeError, match="CUDA is not available"):
            resolve_device("cuda")
        with pytest.warns(UserWarning, match="CPU"):
            assert resolve_device("auto") == torch.device("cpu")


def test_env_transforms_are_composed_from_the_config():
    from leggedrl.runtime.build import make_env
    from leggedrl.transforms import UniformObservationNoise

    env = make_env(compose_cfg("device=cpu", "num_envs=2"), torch.device("cpu"))
    assert [type(t) for t in env.transform] == [UniformObservationNoise]
    quiet = make_env(compose_cfg("device=cpu", "num_envs=2", "noise.enabled=false"), torch.device("cpu"))
    assert len(quiet.transform) == 0
    extra = make_env(
        compose_cfg(
            "device=cpu", "num_envs=2", "+env_transforms.reward_sum={_target_: torchrl.envs.transforms.RewardSum}"
        ),
        torch.device("cpu"),
    )
    assert [type(t).__name__ for t in extra.transform] == ["UniformObservationNoise", "RewardSum"]


def test_matmul_precision_is_applied_and_checked():
    from leggedrl.runtime.build import make_env, make_training_graph

    cfg = compose_cfg("device=cpu", "num_envs=2", "algo.matmul_precision=high")
    env = make_env(cfg, torch.device("cpu"))
    try:
        make_training_graph(cfg, env, torch.device("cpu"))
        assert torch.get_float32_matmul_precision() == "high"
        with pytest.raises(ValueError, match="algo.matmul_precision='tf32' is invalid.*highest"):
            make_training_graph(
                compose_cfg("device=cpu", "num_envs=2", "algo.matmul_precision=tf32"), env, torch.device("cpu")
            )
    finally:
        torch.set_float32_matmul_precision("highest")


def test_seconds_per_call_times_only_the_calls_after_the_warm_up():
    """The benchmarks' timer: warm-up calls (eager step, graph capture) are run but never timed."""
    import time

    from leggedrl.runtime.utils import seconds_per_call

    durations = iter([0.05, 0.05, 0.0, 0.0, 0.0])  # two slow warm-ups, three fast timed calls
    calls = []

    def fn():
        calls.append(1)
        time.sleep(next(durations))

    assert seconds_per_call(fn, 3, torch.device("cpu"), warmup=2) < 0.02
    assert len(calls) == 5


def test_seconds_per_call_by_default_leaves_out_an_eager_call_and_a_graph_capture():
    """The default warm-up is the project's graph convention (eager, then capture), so no benchmark
    times a capture by leaving the argument out."""
    import time

    from leggedrl.runtime.utils import GRAPH_WARMUP_CALLS, seconds_per_call

    assert GRAPH_WARMUP_CALLS == 2
    durations = iter([0.05, 0.05, 0.0, 0.0, 0.0])
    assert seconds_per_call(lambda: time.sleep(next(durations)), 3, torch.device("cpu")) < 0.02
