"""Tests for the actuator models, the SEA data generator and the actuator-net fitting CLI.

Accuracy criterion for the shipped net (leggedrl/envs/actuators/anymal_sea_lstm.pt): on 64 fresh
simulated-SEA sequences of 2 s (a seed never used for training), RMSE against the measured
torque must be < 1.2 N m and < 6 % of the torque std. Measured when the net was fitted:
0.73-0.91 N m and 3.6-4.3 % over ten such 64-sequence sets (0.82 N m, 4.2 % on 1024 sequences;
the sensor-noise floor alone is 0.5 N m), so the bounds leave ~30 % margin.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[3]))  # allow plain `pytest` from anywhere

from leggedrl.envs.actuators import SHIPPED_ANYMAL_NET, ActuatorNet, LSTMActuator, PDActuator, load_lstm_actuator  # noqa: E402
from leggedrl.envs.actuators import fit as fit_actuator  # noqa: E402
from leggedrl.envs.actuators.sea_data import SEADataConfig, generate_sequences, load_dataset  # noqa: E402

HELD_OUT_SEED = 987_654  # never used for the shipped net's training data (seed 0)
MAX_RMSE_NM = 1.2
MAX_RELATIVE_RMSE = 0.06


@pytest.fixture(scope="module")
def shipped_net() -> ActuatorNet:
    """The fitted ANYmal SEA net shipped with the package."""
    return ActuatorNet.load(SHIPPED_ANYMAL_NET)


def _run_steps(actuator: LSTMActuator, steps: int, seed: int) -> None:
    """Drive an actuator with random inputs so its state is non-trivial."""
    gen = torch.Generator().manual_seed(seed)
    shape = (actuator.num_envs, actuator.num_joints)
    for _ in range(steps):
        actuator.torque(0.5 * torch.randn(shape, generator=gen), 5.0 * torch.randn(shape, generator=gen))


def test_shipped_net_reproduces_held_out_sea_torques(shipped_net: ActuatorNet) -> None:
    data = generate_sequences(SEADataConfig(num_sequences=64, num_steps=400, seed=HELD_OUT_SEED))
    x = torch.from_numpy(np.stack([data["pos_error"], data["joint_vel"]], axis=-1))
    with torch.no_grad():
        predicted, _ = shipped_net(x)
    rmse = float(np.sqrt(np.mean((predicted.numpy() - data["torque"]) ** 2)))
    torque_std = float(data["torque"].std())
    assert torque_std > 10.0  # the excitation really spans walking-like torques
    assert rmse < MAX_RMSE_NM, f"RMSE {rmse:.3f} N m"
    assert rmse / torque_std < MAX_RELATIVE_RMSE, f"relative RMSE {rmse / torque_std:.3%}"


def test_stepwise_actuator_matches_sequence_forward(shipped_net: ActuatorNet) -> None:
    """Calling the actuator once per substep equals running the net over the whole sequence."""
    num_envs, num_joints, steps = 3, 4, 30
    gen = torch.Generator().manual_seed(1)
    pos_error = 0.4 * torch.randn(steps, num_envs, num_joints, generator=gen)
    joint_vel = 4.0 * torch.randn(steps, num_envs, num_joints, generator=gen)
    actuator = LSTMActuator(shipped_net, num_envs, num_joints)
    stepwise = torch.stack([actuator.torque(pos_error[t], joint_vel[t]) for t in range(steps)])
    x = torch.stack((pos_error, joint_vel), dim=-1).permute(1, 2, 0, 3).reshape(num_envs * num_joints, steps, 2)
    with torch.no_grad():
        sequence, _ = shipped_net(x)
    expected = sequence.reshape(num_envs, num_joints, steps).permute(2, 0, 1)
    torch.testing.assert_close(stepwise, expected, rtol=1e-5, atol=1e-4)


def test_reset_zeroes_only_masked_worlds(shipped_net: ActuatorNet) -> None:
    num_envs, num_joints = 5, 12
    actuator = LSTMActuator(shipped_net, num_envs, num_joints)
    _run_steps(actuator, 10, seed=2)
    hidden_before, cell_before = actuator.hidden.clone(), actuator.cell.clone()
    mask = torch.tensor([True, False, True, False, False])
    actuator.reset(mask)
    rows = mask.repeat_interleave(num_joints)  # env-major actuator batch
    for before, after in ((hidden_before, actuator.hidden), (cell_before, actuator.cell)):
        assert torch.count_nonzero(after[:, rows]) == 0
        assert torch.equal(after[:, ~rows], before[:, ~rows])
        assert torch.count_nonzero(before[:, rows]) > 0  # there was something to clear


def test_reset_world_behaves_like_fresh_actuator(shipped_net: ActuatorNet) -> None:
    actuator = LSTMActuator(shipped_net, 2, 3)
    _run_steps(actuator, 8, seed=3)
    actuator.reset(torch.tensor([True, False]))
    fresh = LSTMActuator(shipped_net, 2, 3)
    e, v = torch.full((2, 3), 0.2), torch.full((2, 3), -1.0)
    torch.testing.assert_close(actuator.torque(e, v)[0], fresh.torque(e, v)[0])


def test_lstm_state_buffers_updated_in_place(shipped_net: ActuatorNet) -> None:
    actuator = LSTMActuator(shipped_net, 4, 12)
    assert actuator.hidden.shape == (2, 48, 8) and actuator.cell.shape == (2, 48, 8)
    pointers = (actuator.hidden.data_ptr(), actuator.cell.data_ptr())
    _run_steps(actuator, 5, seed=4)
    actuator.reset(torch.tensor([True, False, False, True]))
    _run_steps(actuator, 5, seed=5)
    assert (actuator.hidden.data_ptr(), actuator.cell.data_ptr()) == pointers
    assert torch.count_nonzero(actuator.hidden) > 0


def test_lstm_actuator_optional_clip(shipped_net: ActuatorNet) -> None:
    big_error, zero_vel = torch.full((1, 2), 1.0), torch.zeros(1, 2)
    free, limited = LSTMActuator(shipped_net, 1, 2), LSTMActuator(shipped_net, 1, 2, torque_limit=[10.0, 80.0])
    for _ in range(20):  # from rest the torque builds up over a few steps, like the spring's
        unclipped, clipped = free.torque(big_error, zero_vel), limited.torque(big_error, zero_vel)
    assert unclipped[0, 0] > 10.0
    assert clipped[0, 0] == 10.0
    assert clipped[0, 1] == torch.clamp(unclipped[0, 1], max=80.0)


def test_pd_actuator_formula_and_clip() -> None:
    kp, kd, limit = torch.tensor([80.0, 40.0, 20.0]), torch.tensor([2.0, 1.0, 0.5]), torch.tensor([80.0, 30.0, 5.0])
    pd = PDActuator(kp, kd, limit, num_envs=4)
    assert (pd.num_envs, pd.num_joints) == (4, 3)
    gen = torch.Generator().manual_seed(6)
    pos_error, joint_vel = torch.randn(4, 3, generator=gen), 5.0 * torch.randn(4, 3, generator=gen)
    expected = torch.maximum(torch.minimum(kp * pos_error - kd * joint_vel, limit), -limit)
    torch.testing.assert_close(pd.torque(pos_error, joint_vel), expected)
    assert torch.equal(pd.torque(torch.tensor([[0.1, 0.1, 10.0]]), torch.zeros(1, 3)), torch.tensor([[8.0, 4.0, 5.0]]))
    assert torch.equal(pd.torque(torch.tensor([[-5.0, 0.0, 0.0]]), torch.zeros(1, 3))[0, 0], torch.tensor(-80.0))
    pd.reset(torch.ones(4, dtype=torch.bool))  # stateless: must not fail


def test_net_save_load_roundtrip(tmp_path: Path, shipped_net: ActuatorNet) -> None:
    target = tmp_path / "nets" / "copy.pt"
    shipped_net.save(target, meta={"note": "roundtrip"})
    assert [p.name for p in target.parent.iterdir()] == ["copy.pt"]  # no temp file left behind
    loaded = ActuatorNet.load(target)
    assert loaded.meta == {"note": "roundtrip"} and loaded.hparams() == shipped_net.hparams()
    for key, value in shipped_net.state_dict().items():
        assert torch.equal(loaded.state_dict()[key], value)
    assert shipped_net.hparams() == {"in_scale": (2.0, 0.25), "hidden_size": 8, "num_layers": 2, "out_scale": 20.0}
    assert load_lstm_actuator(2, 12).hidden.shape == (2, 24, 8)


def test_generated_data_fields_and_coverage() -> None:
    data = generate_sequences(SEADataConfig(num_sequences=64, num_steps=200, seed=11))
    for name in ("pos_error", "joint_vel", "torque", "torque_true"):
        assert data[name].shape == (64, 200) and np.isfinite(data[name]).all()
    assert np.percentile(np.abs(data["pos_error"]), 95) > 0.3
    assert np.percentile(np.abs(data["joint_vel"]), 99) > 6.0
    assert np.abs(data["torque_true"]).max() > 50.0


@pytest.mark.slow
def test_fit_cli_end_to_end_lowers_loss(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    data_file, net_file = tmp_path / "sea.npz", tmp_path / "net.pt"
    assert (
        fit_actuator.main(["--generate", str(data_file), "--sequences", "40", "--steps", "120", "--seed", "3"]) is None
    )
    stored = load_dataset(data_file)
    assert stored["torque"].shape == (40, 120) and stored["dt"] == 0.005
    assert stored["params"]["sea"]["spring_stiffness"] > 0
    report = fit_actuator.main(
        ["--data", str(data_file), "--out", str(net_file), "--epochs", "3", "--seq-len", "30", "--batch-size", "16"]
    )
    assert report is not None and report.val_rmse < 0.8 * report.initial_val_rmse
    assert report.history[-1][1] < report.history[0][1]  # training RMSE went down
    assert "val RMSE" in capsys.readouterr().out
    fitted = ActuatorNet.load(net_file)
    assert fitted.meta["val_rmse"] == pytest.approx(report.val_rmse)
