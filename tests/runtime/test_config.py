"""Config composition, the schemas' compose-time errors, robot overrides, the swappable parts, validation."""

from __future__ import annotations

from pathlib import Path

import mujoco
import pytest
import torch
from conftest import CONF, compose_cfg
from hydra.errors import ConfigCompositionException, MissingConfigException
from hydra.utils import instantiate
from omegaconf import OmegaConf

from leggedrl.envs.actuators import LSTMNet, PDServos, resolve_drive
from leggedrl.envs.terrain.ground import PlaneGround, ground_class, make_ground
from leggedrl.envs.terrain.heightfield_ground import HeightfieldGround
from leggedrl.runtime.build import validate
from leggedrl.runtime.config import apply_robot_overrides
from leggedrl.runtime.utils import resolve_device

CONF_DIR = Path(CONF)


def test_default_config_composes_with_the_paper_settings():
    cfg = compose_cfg()
    assert cfg.robot.name == "a1" and cfg.terrain.name == "flat"
    assert cfg.num_envs == 4096 and cfg.num_steps_per_env == 24
    algo = cfg.algo
    assert algo.loss.clip_epsilon == 0.2 and algo.loss.entropy_coeff == 0.01
    assert algo.value_estimator.gamma == 0.99 and algo.value_estimator.lmbda == 0.95
    assert algo["update"].num_epochs == 5 and algo["update"].num_minibatches == 4
    assert algo.lr_scheduler.target_kl == 0.01 and algo.optimizer.lr == 1e-3
    # the robot's reward_overrides merge into the task's reward scales
    rewards = apply_robot_overrides(cfg).env.rewards
    assert rewards.scales.torques == -0.0002 and rewards.scales.tracking_lin_vel == 1.0
    validate(cfg)


def test_rough_terrain_adds_the_height_scan():
    cfg = compose_cfg("terrain=rough")
    assert cfg.env.height_scan.enabled and cfg.terrain.ground._target_.endswith("HeightfieldGround")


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
    assert env.base_env.state.measured_heights.shape == (2, 121)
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


def test_a_rollout_too_small_for_its_minibatches_is_refused_and_an_uneven_split_is_said(caplog):
    with pytest.raises(ValueError, match=r"num_minibatches=7 is invalid: a rollout of 6 samples \(num_envs=2 x"):
        validate(compose_cfg("num_envs=2", "num_steps_per_env=3", "algo.update.num_minibatches=7"))
    with caplog.at_level("WARNING"):
        validate(compose_cfg("num_envs=10", "num_steps_per_env=24", "algo.update.num_minibatches=7"))
    assert "a rollout of 240 samples" in caplog.text and "num_minibatches=7: 2 sit out each epoch" in caplog.text
    with caplog.at_level("WARNING"):  # a recurrent policy's minibatches are of whole env trajectories
        validate(compose_cfg("num_envs=10", "algo.update.num_minibatches=4", "algo.policy.recurrent=gru"))
    assert "a rollout of 10 env trajectories (num_envs=10)" in caplog.text
    caplog.clear()
    with caplog.at_level("WARNING"):
        validate(compose_cfg("num_envs=12", "algo.update.num_minibatches=4", "algo.policy.recurrent=gru"))
        validate(compose_cfg("num_envs=4096"))  # the paper's 98,304 samples in 4 minibatches
    assert "sit out" not in caplog.text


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


def test_matmul_precision_is_applied_on_cuda_checked_and_exact_on_the_cpu():
    from leggedrl.runtime.build import apply_matmul_precision, make_env, make_training_graph

    cfg = compose_cfg("device=cpu", "num_envs=2", "algo.matmul_precision=high")
    env = make_env(cfg, torch.device("cpu"))
    try:
        assert apply_matmul_precision("high", torch.device("cuda")) == "high"  # no GPU needed to set it
        assert torch.get_float32_matmul_precision() == "high"
        make_training_graph(cfg, env, torch.device("cpu"))
        assert torch.get_float32_matmul_precision() == "highest"  # the CPU stays exact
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


# ----------------------------------------------------------------------------- schemas (compose time)
@pytest.mark.parametrize(
    "override, field",
    [
        ("num_envs=abc", "num_envs"),
        ("max_iterations=1.5", "max_iterations"),
        ("seed=one", "seed"),
        ("env.decimation=fast", "env.decimation"),
        ("env.physics.dt=small", "env.physics.dt"),
        ("env.physics.iterations=many", "env.physics.iterations"),
        ("sync_free_reset=maybe", "sync_free_reset"),
    ],
)
def test_a_wrong_type_fails_at_compose_time_naming_the_field(override, field):
    with pytest.raises(ConfigCompositionException) as err:
        compose_cfg(override)
    assert f"full_key: {field}\n" in str(err.value.__cause__)


@pytest.mark.parametrize(
    "override, accepted",
    [
        ("env.physics.integrator=rk9", "[euler, implicitfast]"),
        ("env.physics.cone=round", "[pyramidal, elliptic]"),
        ("env.physics.cuda_output=sass", "[auto, ptx, cubin]"),
        ("env.physics.hfield_side_contacts=off", "[drop, mjwarp]"),
    ],
)
def test_an_unknown_choice_fails_at_compose_time_listing_the_accepted_ones(override, accepted):
    field, value = override.split("=")
    with pytest.raises(ConfigCompositionException) as err:
        compose_cfg(override)
    cause = str(err.value.__cause__)
    assert f"Invalid value '{value}', expected one of {accepted}" in cause and f"full_key: {field}" in cause


def test_a_valid_choice_reaches_the_model_as_its_string():
    from leggedrl.envs.scene import build_scene, plane_ground

    physics = compose_cfg("env.physics.integrator=euler", "env.physics.cone=elliptic").env.physics
    assert physics.integrator == "euler" and str(physics.cone) == "elliptic"
    model, _ = build_scene(compose_cfg().robot, physics, plane_ground)
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_EULER
    assert model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC


DEVICE_ERROR = r"device='tpu' is invalid: it must be one of auto, cuda, cpu, cuda:N"
TIME_LIMIT_ERROR = r"time_limit_s=-?\d+(\.0)? is invalid: it must be > 0 seconds, or null"


@pytest.mark.parametrize(
    "override, error",
    [
        *[(f"device={d}", None) for d in ("auto", "cpu", "cuda", "cuda:1")],
        ("device=tpu", DEVICE_ERROR),
        *[(f"time_limit_s={t}", None) for t in ("null", "3600", "0.5")],
        *[(f"time_limit_s={t}", TIME_LIMIT_ERROR) for t in ("0", "-10")],
    ],
)
def test_the_device_and_the_time_limit_are_checked_naming_the_field(override, error):
    cfg = compose_cfg(override)
    if error is None:
        validate(cfg)
    else:
        with pytest.raises(ValueError, match=error):
            validate(cfg)


def test_the_sweep_presets_compose_against_the_schema():
    assert compose_cfg("+sweep=timeout_ablation").study.name == "timeout_ablation"
    cfg = compose_cfg("+sweep=parallelism", "num_envs=2048", "study.batch_size=49152")
    assert cfg.num_steps_per_env == 24  # looked up in the study's table, typed int by the schema


# ----------------------------------------------------------------------------- robots
# Each robot's effective env.rewards, written out from the robot files as they were when they still wrote
# into `env` (# @package _global_): moving them to robot.reward_overrides must not change a value.
TASK_SCALES = {
    "termination": -0.0,
    "tracking_lin_vel": 1.0,
    "tracking_ang_vel": 0.5,
    "lin_vel_z": -2.0,
    "ang_vel_xy": -0.05,
    "orientation": -0.0,
    "torques": -0.00001,
    "dof_vel": -0.0,
    "dof_acc": -2.5e-7,
    "base_height": -0.0,
    "feet_air_time": 1.0,
    "collision": -1.0,
    "action_rate": -0.01,
    "stand_still": -0.0,
}
TASK_REWARDS = {
    "only_positive_rewards": True,
    "tracking_sigma": 0.25,
    "soft_torque_limit": 1.0,
    "base_height_target": 1.0,
    "max_contact_force": 100.0,
}
UNITREE = {
    **TASK_REWARDS,
    "scales": {**TASK_SCALES, "torques": -0.0002, "dof_pos_limits": -10.0},
}
ANYMAL = {**TASK_REWARDS, "base_height_target": 0.5, "max_contact_force": 500.0, "scales": TASK_SCALES}
EXPECTED_REWARDS = {
    "a1": {**UNITREE, "base_height_target": 0.25},
    "go1": {**UNITREE, "base_height_target": 0.34},
    "anymal_b": ANYMAL,
    "anymal_c": ANYMAL,
    "anymal_c_arm": ANYMAL,
    "cassie": {
        **TASK_REWARDS,
        "only_positive_rewards": False,
        "soft_torque_limit": 0.9,
        "max_contact_force": 300.0,
        "scales": {
            **TASK_SCALES,
            "termination": -200.0,
            "tracking_ang_vel": 1.0,
            "torques": -5.0e-6,
            "dof_acc": -2.0e-7,
            "lin_vel_z": -0.5,
            "feet_air_time": 5.0,
            "dof_pos_limits": -1.0,
            "no_fly": 0.25,
            "dof_vel": -0.0,
            "ang_vel_xy": -0.0,
            "feet_contact_forces": -0.0,
        },
    },
}
EXPECTED_ADDED_MASS = {"a1": None, "go1": None, "cassie": None, "anymal_b": [-5, 5], "anymal_c": [-5, 5]}
EXPECTED_ADDED_MASS["anymal_c_arm"] = [-5, 5]
EXPECTED_DRIVE = {"a1": PDServos(), "go1": PDServos(), "cassie": PDServos()}
EXPECTED_DRIVE.update({r: LSTMNet("anymal_sea_lstm.pt") for r in ("anymal_b", "anymal_c", "anymal_c_arm")})
ROBOTS = sorted(p.stem for p in (CONF_DIR / "robot").glob("*.yaml"))
TERRAINS = sorted(p.stem for p in (CONF_DIR / "terrain").glob("*.yaml"))


def test_the_expected_robots_and_terrains_are_all_here():
    assert ROBOTS == sorted(EXPECTED_REWARDS)
    assert {"flat", "rough", "stairs_up", "stairs_down", "slopes", "rough_slopes", "obstacles"} <= set(TERRAINS)


@pytest.mark.parametrize("robot", ROBOTS)
def test_a_robot_file_is_its_own_package_and_writes_nothing_else(robot):
    text = (CONF_DIR / "robot" / f"{robot}.yaml").read_text()
    assert text.startswith("# @package robot\n")
    cfg = compose_cfg(f"robot={robot}")
    default_rewards = compose_cfg().env.rewards  # a1's file does not touch env.rewards either
    assert cfg.env.rewards == default_rewards and cfg.robot.name == robot


@pytest.mark.parametrize("robot", ROBOTS)
def test_each_robot_gets_the_same_reward_settings_as_before(robot):
    env = apply_robot_overrides(compose_cfg(f"robot={robot}")).env
    assert OmegaConf.to_container(env.rewards) == EXPECTED_REWARDS[robot]
    assert env.domain_rand.added_mass_range == EXPECTED_ADDED_MASS[robot]


def test_apply_robot_overrides_is_idempotent_and_leaves_its_input_alone():
    cfg = compose_cfg("robot=cassie", "terrain=rough")
    once = apply_robot_overrides(cfg)
    assert apply_robot_overrides(once) == once
    assert cfg.env.rewards.scales.termination == -0.0  # the input is not modified


def test_a_robot_reward_value_is_changed_through_its_overrides():
    cfg = apply_robot_overrides(compose_cfg("robot=a1", "robot.reward_overrides.scales.torques=-0.001"))
    assert cfg.env.rewards.scales.torques == -0.001
    cfg = apply_robot_overrides(compose_cfg("robot=anymal_c", "env.rewards.scales.torques=-0.001"))
    assert cfg.env.rewards.scales.torques == -0.001  # anymal_c does not override it: the task value counts


@pytest.mark.parametrize("terrain, enabled", [("flat", False), ("rough", True)])
def test_cassie_keeps_its_11_by_11_height_scan_following_the_terrain(terrain, enabled):
    scan = apply_robot_overrides(compose_cfg("robot=cassie", f"terrain={terrain}")).env.height_scan
    expected = {"enabled": enabled, "x_range": [-0.5, 0.5], "y_range": [-0.5, 0.5], "step": 0.1}
    assert OmegaConf.to_container(scan) == expected


@pytest.mark.parametrize("robot", ROBOTS)
@pytest.mark.parametrize("terrain", TERRAINS)
def test_every_robot_composes_on_every_terrain_with_its_drive_and_ground(robot, terrain):
    cfg = apply_robot_overrides(compose_cfg(f"robot={robot}", f"terrain={terrain}"))
    resolved = OmegaConf.to_container(cfg, resolve=True)
    assert resolved["run_name"] == f"{robot}_{terrain}"
    assert resolve_drive(cfg.env.robot) == EXPECTED_DRIVE[robot]
    expected_ground = PlaneGround if terrain == "flat" else HeightfieldGround
    assert ground_class(cfg.env.terrain) is expected_ground
    assert cfg.env.height_scan.enabled == (terrain != "flat")


# ----------------------------------------------------------------------------- swappable parts
def test_a_cheap_build_uses_the_configured_ground_and_drive(env):
    """The session env (a1, flat, 4 worlds on the CPU): a plane and PD servos."""
    assert type(env.ground) is PlaneGround and env.actuator_net is None
    assert env.reward_fn is not None and env.reward_cfg["base_height_target"] == 0.25


def test_the_grounds_are_built_from_their_targets_and_from_old_kinds():
    rough = compose_cfg("terrain=rough", "terrain.num_rows=2", "terrain.num_cols=5", "terrain.level_range=[0,1]")
    terrain = OmegaConf.to_container(rough.terrain)
    generator = torch.Generator().manual_seed(0)
    made = make_ground(instantiate(terrain), 2, torch.device("cpu"), generator)  # as the env gets it
    assert type(made) is HeightfieldGround
    assert type(make_ground(terrain, 2, torch.device("cpu"), generator)) is HeightfieldGround  # a bare node
    legacy = {k: v for k, v in terrain.items() if k != "ground"}
    assert type(make_ground({**legacy, "kind": "heightfield"}, 2, torch.device("cpu"), generator)) is HeightfieldGround
    assert type(make_ground({"kind": "plane"}, 2, torch.device("cpu"), generator)) is PlaneGround
    with pytest.raises(ValueError, match=r"terrain.kind='mud' is not one of \['heightfield', 'plane'\]"):
        make_ground({"kind": "mud"}, 2, torch.device("cpu"), generator)


def test_the_drives_are_built_from_their_targets_and_from_old_strings():
    from leggedrl.envs.actuators import LSTMActuator

    node = compose_cfg("robot=anymal_c").robot
    drive = resolve_drive(node)
    assert drive == LSTMNet("anymal_sea_lstm.pt") and drive.torque_controlled
    assert isinstance(drive.make(2, 12, torch.device("cpu")), LSTMActuator)
    assert resolve_drive({"actuator": "lstm", "actuator_net": "anymal_sea_lstm.pt"}) == drive  # an old run's config
    assert resolve_drive({"actuator": "pd"}) == PDServos() == resolve_drive({})
    swapped = compose_cfg("robot=a1", "++robot.actuator={_target_: leggedrl.envs.actuators.LSTMNet, file: net.pt}")
    assert resolve_drive(swapped.robot) == LSTMNet("net.pt")  # as docs/config.md shows
    with pytest.raises(ValueError, match=r"robot.actuator='sea' is not a drive.*\('pd', 'lstm'\)"):
        resolve_drive({"actuator": "sea"})
    with pytest.raises(ValueError, match=r"robot.actuator.file='missing.pt' not found; shipped nets: \['anymal_sea"):
        LSTMNet("missing.pt").make(2, 12, torch.device("cpu"))


@pytest.mark.parametrize("choice, update_class", [("eager", "PPOUpdate"), ("cuda_graph", "GraphedPPOUpdate")])
def test_the_update_group_picks_the_update_class(env, choice, update_class):
    from leggedrl.runtime.build import make_training_graph

    cfg = compose_cfg("device=cpu", "num_envs=4", f"algo/update={choice}", "algo.update.num_epochs=3")
    graph = make_training_graph(cfg, env, torch.device("cpu"))
    assert type(graph.update).__name__ == update_class and graph.update.num_epochs == 3
    assert graph.update.loss_module is graph.loss and graph.update.optimizer is graph.optimizer


def test_the_old_cuda_graph_flag_names_the_group_that_replaced_it(env):
    from leggedrl.runtime.build import make_training_graph

    with pytest.raises(ValueError, match=r"algo/update=cuda_graph\|eager"):
        make_training_graph(compose_cfg("+algo.update.cuda_graph=true"), env, torch.device("cpu"))


@pytest.mark.parametrize(
    "choice, collector_class",
    [("lean", "leggedrl.collectors.LeanCollector"), ("torchrl", "torchrl.collectors.Collector")],
)
def test_the_collector_group_picks_the_collector_and_build_passes_the_same_arguments(env, choice, collector_class):
    from hydra.utils import get_class

    from leggedrl.models import make_actor
    from leggedrl.runtime.build import make_collector

    cfg = compose_cfg("device=cpu", "num_envs=4", f"algo/collector={choice}", "num_steps_per_env=3")
    actor = make_actor(env.observation_spec["observation"].shape[-1], env.action_spec.shape[-1], [8])
    collector = make_collector(cfg, env, actor, torch.device("cpu"))
    try:
        assert type(collector) is get_class(collector_class)
        assert next(iter(collector)).shape == (4, 3)  # frames_per_batch = num_steps_per_env x num_envs
    finally:
        collector.shutdown()


def test_a_command_line_reward_value_that_the_robot_overrides_is_refused_naming_the_key_to_use():
    """`env.rewards.scales.torques=...` with a1 (whose file sets torques) would be replaced by the robot's value."""
    from leggedrl.runtime.config import _refuse_shadowed_overrides

    robot = compose_cfg("robot=a1").robot
    with pytest.raises(ValueError, match=r"override robot\.reward_overrides\.scales\.torques instead"):
        _refuse_shadowed_overrides(robot, ["env.rewards.scales.torques=-0.001"])
    _refuse_shadowed_overrides(robot, ["env.rewards.scales.collision=-2.0", "num_envs=8"])  # a1 leaves these alone
    cassie = compose_cfg("robot=cassie").robot
    with pytest.raises(ValueError, match=r"env\.height_scan\.step is set by robot 'cassie'"):
        _refuse_shadowed_overrides(cassie, ["env.height_scan.step=0.2"])


@pytest.mark.slow
def test_the_train_command_refuses_a_shadowed_reward_value(tmp_path):
    import subprocess
    import sys

    args = ["robot=a1", "env.rewards.scales.torques=-0.001", "device=cpu", f"hydra.run.dir={tmp_path}"]
    result = subprocess.run(
        [sys.executable, "-m", "leggedrl.train", *args],
        cwd=CONF_DIR.parent,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode != 0 and "override robot.reward_overrides.scales.torques instead" in result.stderr
