"""The DC-motor actuator: its torque-speed envelope on numbers, its config node, an A1 standing on it."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from conftest import compose_cfg

from leggedrl.envs.actuators import DCMotor, DCMotorActuator, resolve_drive
from leggedrl.envs.scene import SceneInfo

A1_DC_MOTOR = "+robot/actuator=a1_dc_motor"


def motor(num_envs=1, **kwargs) -> DCMotorActuator:
    args = dict(kp=20.0, kd=0.5, saturation_torque=30.0, velocity_limit=20.0, torque_limit=25.0)
    args.update(kwargs)
    return DCMotorActuator(num_envs=num_envs, **{k: [v] * 3 for k, v in args.items()})  # 3 equal joints


def test_envelope_is_linear_in_speed_and_clipped_to_the_torque_limit():
    m = motor()  # stall 30 N m, no-load 20 rad/s, limit 25 N m
    qdot = torch.tensor([[0.0, 10.0, 20.0]])
    lower, upper = m.torque_envelope(qdot)
    # at rest: +-stall, cut to the limit; at half speed: half the stall torque forward, 1.5x (cut) backward;
    # at no-load speed: nothing left forward
    np.testing.assert_allclose(upper.numpy(), [[25.0, 15.0, 0.0]])
    np.testing.assert_allclose(lower.numpy(), [[-25.0, -25.0, -25.0]])
    lower, upper = m.torque_envelope(torch.tensor([[-10.0, 30.0, -30.0]]))
    np.testing.assert_allclose(upper.numpy(), [[25.0, 0.0, 25.0]])  # past no-load speed: no forward torque
    np.testing.assert_allclose(lower.numpy(), [[-15.0, -25.0, 0.0]])  # mirror image
    wide = motor(torque_limit=100.0)
    lower, upper = wide.torque_envelope(torch.tensor([[0.0, 10.0, -10.0]]))
    np.testing.assert_allclose(upper.numpy(), [[30.0, 15.0, 45.0]])  # the line itself, below the limit
    np.testing.assert_allclose(lower.numpy(), [[-30.0, -45.0, -15.0]])


def test_torque_is_the_pd_law_inside_the_envelope_and_the_envelope_outside():
    m = motor()
    qdot = torch.tensor([[0.0, 10.0, 10.0]])
    error = torch.tensor([[0.1, 0.5, -2.0]])
    # PD: 2 - 0, 10 - 5 = 5 (inside +15), -40 - 5 = -45 (cut to -25)
    np.testing.assert_allclose(m.torque(error, qdot).numpy(), [[2.0, 5.0, -25.0]])
    np.testing.assert_allclose(m.torque(torch.tensor([[0.0, 5.0, 0.0]]), qdot).numpy()[0, 1], 15.0)  # 95 -> 15


def test_gains_are_per_world_buffers():
    m = motor(num_envs=2)
    assert m.kp.shape == (2, 3) and m.kd.shape == (2, 3)
    m.kp[1] *= 2.0
    tau = m.torque(torch.full((2, 3), 0.1), torch.zeros(2, 3))
    np.testing.assert_allclose(tau.numpy(), [[2.0] * 3, [4.0] * 3])


def test_bad_motor_values_are_refused():
    with pytest.raises(ValueError, match="velocity_limit must be > 0"):
        motor(velocity_limit=0.0)


def scene(joints=("FL_hip_joint", "FL_calf_joint")) -> SceneInfo:
    j = len(joints)
    return SceneInfo(
        joint_names=list(joints),
        default_joint_pos=np.zeros(j),
        kp=np.full(j, 20.0),
        kd=np.full(j, 0.5),
        torque_limits=np.array([20.0, 55.0])[:j],
        joint_limits=np.zeros((j, 2)),
        foot_sensor_adr=np.zeros(0, dtype=np.int64),
        penalized_sensor_adr=np.zeros(0, dtype=np.int64),
        termination_sensor_adr=np.zeros(0, dtype=np.int64),
        robot_geom_ids=np.zeros(0, dtype=np.int64),
        base_body_id=1,
    )


def test_the_drive_reads_numbers_or_mappings_by_joint_name():
    drive = DCMotor(saturation_torque={"hip": 10.0, "calf": 40.0}, velocity_limit=21.0)
    assert drive.torque_controlled and drive.name == "dc_motor"
    m = drive.make(3, 2, torch.device("cpu"), scene=scene())
    assert m.saturation_torque.tolist() == [10.0, 40.0]
    assert m.torque_limit.tolist() == [20.0, 55.0]  # the MJCF's, when not given
    assert m.kp.shape == (3, 2) and torch.all(m.kp == 20.0) and torch.all(m.kd == 0.5)
    assert DCMotor(30.0, 21.0, torque_limit=33.5).make(1, 2, "cpu", scene=scene()).torque_limit.tolist() == [33.5] * 2
    unmatched = r"saturation_torque: no key matches joint 'FL_calf_joint'; keys are \['hip'\]"
    with pytest.raises(ValueError, match=unmatched):
        DCMotor({"hip": 10.0}, 21.0).make(1, 2, "cpu", scene=scene())
    with pytest.raises(ValueError, match="robot.actuator.velocity_limit is required"):
        DCMotor(30.0).make(1, 2, "cpu", scene=scene())


def test_the_shipped_a1_preset_composes_into_a_dc_motor():
    robot = compose_cfg(A1_DC_MOTOR).robot
    assert resolve_drive(robot) == DCMotor(saturation_torque=33.5, velocity_limit=21.0)


def settled(*overrides: str):
    """A 2-world A1 after 2 s of zero actions from its spawn (the drop has settled)."""
    from leggedrl.runtime.build import make_env

    cfg = compose_cfg("device=cpu", "num_envs=2", *overrides)
    env = make_env(cfg, torch.device("cpu"), noise=False).base_env
    td = env.reset()
    env.state.episode_length.zero_()
    env.sim.qvel.zero_()
    for _ in range(100):
        td["action"] = torch.zeros(2, 12)
        _, td = env.step_and_maybe_reset(td)
    return env


@pytest.mark.slow
def test_a1_on_dc_motors_stands_on_its_default_pose_and_feet_carry_its_weight():
    env = settled(A1_DC_MOTOR)
    assert isinstance(env.actuator_net, DCMotorActuator)
    assert np.all(env.sim.mj_model.actuator_biasprm[:, :3] == 0.0)  # servos switched to torque motors
    assert not env.state.terminated.any()
    assert torch.all(env.state.base_pos[:, 2] > 0.2), env.state.base_pos[:, 2]
    weight = float(env.sim.mj_model.body_subtreemass[1]) * 9.81
    np.testing.assert_allclose(env.state.foot_forces[..., 2].abs().sum(dim=1).numpy(), weight, rtol=0.15)
    assert env.state.torques.abs().max() > 1.0  # the torque motors carry the load
    # standing needs a few N m, far inside the envelope: the motors are the PD law, so the pose (the
    # default one, sagged by gravity against kp = 20) is the PD servos' pose
    servos = settled()
    np.testing.assert_allclose(
        env.state.joint_pos.numpy(), servos.state.joint_pos.numpy(), atol=0.06
    )  # stance differs a little
    assert (env.state.joint_pos - env.default_joint_pos).abs().max() < 0.3
