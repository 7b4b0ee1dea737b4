"""Data-parallel training on the CPU (gloo): two ranks stay bit-identical, equal one rank on the same
data, share one learning rate; a tiny 2-rank `torchrun -m leggedrl.train` run trains and rank 0 alone saves.
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
from pathlib import Path

import pytest
import torch
import torch.multiprocessing as mp
from conftest import subprocess_env
from tensordict import TensorDict
from torchrl.envs.utils import ExplorationType, set_exploration_type
from torchrl.objectives import KLAdaptiveLR

from leggedrl.models import make_actor, make_critic
from leggedrl.objectives import PPOUpdate, RslClipPPOLoss
from leggedrl.runtime import distributed
from leggedrl.runtime.stop_signal import StopSignal

N_PER_RANK, OBS, ACT = 32, 8, 3
EPOCHS, MINIBATCHES = 3, 2
UPDATE_SEED = 7  # rank r shuffles with UPDATE_SEED + r, as training does


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class RecordingKLAdaptiveLR(KLAdaptiveLR):
    """KLAdaptiveLR that keeps the KL it was given and the learning rate after each step."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.kls, self.lrs = [], []

    def step(self, kl):
        super().step(kl)
        self.kls.append(float(kl))
        self.lrs.append(self.optimizer.param_groups[0]["lr"])


def _graph(init_seed: int, update_seed: int, **sync):
    torch.manual_seed(init_seed)
    actor, critic = make_actor(OBS, ACT, (16,)), make_critic(OBS, (16,))
    loss = RslClipPPOLoss(
        actor_network=actor,
        critic_network=critic,
        clip_epsilon=0.2,
        clip_value=0.2,
        loss_critic_type="l2",
        critic_coeff=1.0,
        entropy_coeff=0.01,
    )
    opt = torch.optim.Adam(loss.parameters(), lr=1e-3)
    sched = RecordingKLAdaptiveLR(opt, target_kl=0.01, factor=1.5, min_lr=1e-5, max_lr=1e-2)
    update = PPOUpdate(
        loss,
        opt,
        sched,
        num_epochs=EPOCHS,
        num_minibatches=MINIBATCHES,
        generator=torch.Generator().manual_seed(update_seed),
        **sync,
    )
    return actor, loss, sched, update


def _rollout(actor, data_seed: int, n: int = N_PER_RANK) -> TensorDict:
    """A synthetic rollout of `n` samples from `actor` (the behaviour policy), fixed by `data_seed`."""
    g = torch.Generator().manual_seed(data_seed)
    td = TensorDict({"observation": torch.randn(n, OBS, generator=g)}, [n])
    torch.manual_seed(data_seed)  # the action noise
    with torch.no_grad(), set_exploration_type(ExplorationType.RANDOM):  # sampled, as in a rollout
        actor(td)
    td["advantage"] = torch.randn(n, 1, generator=g)
    td["value_target"] = torch.randn(n, 1, generator=g)
    td["state_value"] = torch.randn(n, 1, generator=g)
    return td


def _params(loss) -> list[torch.Tensor]:
    return [p.detach().clone() for p in loss.parameters()]


def _worker(rank: int, world_size: int, port: int, out_dir: str) -> None:
    os.environ.update(
        RANK=str(rank), WORLD_SIZE=str(world_size), LOCAL_RANK=str(rank), MASTER_ADDR="127.0.0.1", MASTER_PORT=str(port)
    )
    torch.set_num_threads(1)
    device = distributed.init("cpu")
    assert device.type == "cpu" and distributed.world_size() == world_size and distributed.rank() == rank
    assert distributed.is_main() == (rank == 0)
    try:
        local_kls = []

        def kl_sync(kl):
            local_kls.append(float(kl))
            return distributed.all_reduce_mean_(kl)

        # each rank initialises differently (its own seed); the broadcast makes them rank 0's
        actor, loss, sched, update = _graph(
            init_seed=rank, update_seed=UPDATE_SEED + rank, grad_sync=distributed.average_gradients, kl_sync=kl_sync
        )
        distributed.broadcast_parameters(loss)
        initial = _params(loss)
        reference_actor = _graph(init_seed=0, update_seed=0)[0]  # what rank 0 initialised
        batch = _rollout(reference_actor, data_seed=100 + rank)  # rank r's own half of the data
        metrics = update(batch)

        stats = {
            "finished_episodes": [2.0, 6.0][rank],
            "unstable_worlds": float(rank),
            "mean_return": [10.0, 20.0][rank],
            "terrain_level": [1.0, 3.0][rank],
        }
        if rank == 1:  # a per-episode key rank 0 lacks, as a rank without finished episodes would
            stats["rew_tracking"] = 0.5
        reduced = distributed.reduce_stats(
            stats,
            sum_keys=("finished_episodes", "unstable_worlds"),
            count_key="finished_episodes",
            counted=lambda k: k.startswith("rew_") or k == "mean_return",
        )
        stop = StopSignal()  # one rank asked to stop (e.g. its SIGTERM came first): every rank stops
        stop_seen = [stop.requested(device)]
        if rank == 1:
            stop.request()
        stop_seen.append(stop.requested(device))
        torch.save(
            {
                "stop_seen": stop_seen,
                "initial": initial,
                "final": _params(loss),
                "lrs": sched.lrs,
                "synced_kls": sched.kls,
                "local_kls": local_kls,
                "metrics": metrics,
                "reduced": reduced,
            },
            Path(out_dir) / f"rank{rank}.pt",
        )
    finally:
        distributed.shutdown()


@pytest.fixture(scope="module")
def two_ranks(tmp_path_factory):
    out = tmp_path_factory.mktemp("ddp")
    mp.spawn(_worker, args=(2, _free_port(), str(out)), nprocs=2, join=True)
    return [torch.load(out / f"rank{r}.pt", weights_only=False) for r in range(2)]


def test_ranks_start_and_end_bit_identical(two_ranks):
    r0, r1 = two_ranks
    for a, b in zip(r0["initial"], r1["initial"]):
        assert torch.equal(a, b)  # broadcast_parameters
    assert any(not torch.equal(a, b) for a, b in zip(r0["initial"], r0["final"]))  # it trained
    for a, b in zip(r0["final"], r1["final"]):
        assert torch.equal(a, b)  # averaged gradients: the same step everywhere
    assert r0["metrics"]["kl"] == r1["metrics"]["kl"]


def test_a_stop_request_on_one_rank_stops_every_rank(two_ranks):
    assert [r["stop_seen"] for r in two_ranks] == [[False, True], [False, True]]


def test_learning_rate_stays_identical_across_ranks(two_ranks):
    r0, r1 = two_ranks
    assert len(r0["lrs"]) == EPOCHS * MINIBATCHES
    assert r0["local_kls"] != r1["local_kls"]  # each rank's own KL differs ...
    assert r0["synced_kls"] == r1["synced_kls"]  # ... the scheduler sees their mean ...
    assert r0["lrs"] == r1["lrs"]  # ... so the learning rate is the same on every rank
    assert r0["lrs"][-1] != 1e-3
    torch.testing.assert_close(
        torch.tensor(r0["synced_kls"]), (torch.tensor(r0["local_kls"]) + torch.tensor(r1["local_kls"])) / 2
    )


def test_two_ranks_equal_one_rank_on_the_same_data(two_ranks):
    """One process on both halves; its minibatch k is the union of the ranks' minibatches k.

    Every loss term is a mean over the minibatch, so with equally sized halves the mean of the ranks'
    gradients (and KLs) is the single process's gradient (KL): the runs agree up to float rounding.
    """
    actor, loss, sched, update = _graph(init_seed=0, update_seed=UPDATE_SEED)
    halves = [_rollout(actor, data_seed=100 + r) for r in range(2)]
    # the permutations each rank and the single process will draw
    rank_perm = [torch.randperm(N_PER_RANK, generator=torch.Generator().manual_seed(UPDATE_SEED + r)) for r in range(2)]
    full_perm = torch.randperm(2 * N_PER_RANK, generator=torch.Generator().manual_seed(UPDATE_SEED))
    m = N_PER_RANK // MINIBATCHES
    ordered = torch.cat([halves[r][rank_perm[r][k * m : (k + 1) * m]] for k in range(MINIBATCHES) for r in range(2)])
    batch = ordered.clone()
    batch[full_perm] = ordered  # so that batch[full_perm[chunk k]] is the union of the ranks' chunks k
    update(batch)

    r0 = two_ranks[0]
    for a, b in zip(r0["initial"], _graph(init_seed=0, update_seed=0)[1].parameters()):
        assert torch.equal(a, b.detach())  # the ranks started from this run's parameters
    assert sched.lrs == pytest.approx(r0["lrs"])
    torch.testing.assert_close(torch.tensor(sched.kls), torch.tensor(r0["synced_kls"]), rtol=1e-4, atol=1e-7)
    for a, b in zip(_params(loss), r0["final"]):
        torch.testing.assert_close(a, b, rtol=1e-5, atol=1e-6)


def test_reduce_stats_sums_counts_and_weights_episode_means(two_ranks):
    for r in two_ranks:
        s = r["reduced"]
        assert s["finished_episodes"] == 8.0 and s["unstable_worlds"] == 1.0  # summed
        assert s["mean_return"] == pytest.approx((2 * 10.0 + 6 * 20.0) / 8)  # weighted by episodes
        assert s["rew_tracking"] == pytest.approx(0.5)  # only rank 1 reported it
        assert s["terrain_level"] == pytest.approx(2.0)  # plain mean over equally sized ranks


def test_helpers_are_no_ops_without_torchrun(monkeypatch):
    for var in ("RANK", "WORLD_SIZE", "LOCAL_RANK"):
        monkeypatch.delenv(var, raising=False)
    assert distributed.init("cpu") == torch.device("cpu") and not distributed.active()
    assert distributed.rank() == 0 and distributed.world_size() == 1 and distributed.is_main()
    t = torch.tensor([1.0, 2.0])
    assert distributed.all_reduce_mean_(t) is t and t.tolist() == [1.0, 2.0]
    stats = {"finished_episodes": 3.0, "mean_return": 1.5}
    assert distributed.reduce_stats(stats, sum_keys=("finished_episodes",)) == stats
    distributed.shutdown()


@pytest.mark.slow
def test_torchrun_two_ranks_train_and_only_rank_0_writes(tmp_path):
    run, cwd = tmp_path / "run", tmp_path / "cwd"
    cwd.mkdir()
    cmd = [
        sys.executable,
        "-m",
        "torch.distributed.run",
        "--nproc_per_node=2",
        f"--master_port={_free_port()}",
        "-m",
        "leggedrl.train",
        "device=cpu",
        "num_envs=4",
        "num_steps_per_env=4",
        "max_iterations=2",
        "algo.update.num_minibatches=2",
        "algo.update.num_epochs=2",
        "save_interval=1",
        "logger=none",
        f"hydra.run.dir={run}",
    ]
    env = subprocess_env(OMP_NUM_THREADS="1")
    proc = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert (run / "model_1.pt").exists() and (run / "model_2.pt").exists()
    assert proc.stdout.count("Learning iteration 2/2") == 1  # rank 0 alone logs
    assert "Total timesteps: 64" in " ".join(proc.stdout.split())  # 2 ranks x 4 envs x 4 steps x 2 iterations
    assert list(cwd.iterdir()) == []  # rank 1 wrote nothing
