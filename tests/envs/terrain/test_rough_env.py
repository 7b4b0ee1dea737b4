"""LeggedEnv on a small procedural heightfield: 235-d observation, height scan, curriculum at reset."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from conftest import compose_cfg
from tensordict import TensorDict

from leggedrl.envs.terrain.generation import scan_points_world

SMALL = (
    "device=cpu",
    "num_envs=4",
    "terrain=rough",
    "terrain.num_rows=3",
    "terrain.num_cols=5",
    "terrain.border_size=2.0",
    "terrain.level_range=[0,2]",
    "terrain.max_init_level=1",
)


@pytest.fixture(scope="module")
def rough_env():
    from leggedrl.runtime.build import make_env

    return make_env(compose_cfg(*SMALL), torch.device("cpu"), noise=False).base_env


def test_observation_has_the_187_point_height_scan(rough_env):
    env = rough_env
    td = env.reset()
    assert td["observation"].shape == (4, 235)
    assert env.obs_layout["height_scan"] == slice(48, 235)
    world = scan_points_world(env.height_points, env.state.base_pos, env.state.base_quat)
    direct = env.ground.sampler.sample(world)
    expected = (env.state.base_pos[:, 2:3] - 0.5 - direct).clamp(-1, 1) * 5.0
    torch.testing.assert_close(td["observation"][:, 48:], expected)


def test_robots_spawn_on_their_tiles_above_the_surface(rough_env):
    env = rough_env
    env.reset()
    origins = env.ground.tile_origins[env.ground.levels, env.ground.cols]
    assert torch.all((env.state.base_pos[:, :2] - origins[:, :2]).abs() <= 1.0 + 1e-5)
    height = env.state.base_pos[:, 2] - env.ground.heights(env.state.base_pos[:, :2])
    assert torch.all(height > 0.3), height
    assert set(env.ground.levels.tolist()) <= {0, 1}


def test_curriculum_promotes_robots_that_walked_far_and_demotes_idle_ones(rough_env):
    env = rough_env
    env.reset()
    levels = env.ground.levels.clone()
    origins = env.ground.origins.clone()
    env.commands.values[:, :2] = torch.tensor([1.0, 0.0])  # asked for 20 m: walking < 10 m is "too little"
    env.sim.qpos[0, :2] = origins[0, :2] + torch.tensor([5.0, 0.0])  # walked 5 m > 4 m: promote
    env.sim.qpos[1, :2] = origins[1, :2]  # stayed: demote (clipped at 0)
    mask = torch.tensor([[True], [True], [False], [False]])
    env.reset(TensorDict({"_reset": mask}, batch_size=[4]))
    new = env.ground.levels
    assert new[0] == min(levels[0] + 1, 2) or (levels[0] == 2 and 0 <= new[0] <= 2)
    assert new[1] == max(levels[1] - 1, 0)
    assert torch.equal(new[2:], levels[2:])
    assert "terrain_level" in env.pop_episode_stats()


def test_a_foot_pressed_into_the_full_size_terrain_gets_a_shallow_contact_everywhere():
    """MJWarp collides with each heightfield prism by float32 GJK/EPA in the field's frame. With the
    whole 130 m x 210 m terrain as one field, a 2 cm foot sphere pressed 2.7 cm into flat ground
    tens of metres from the field centre got contacts up to metres deep (those worlds blew up)."""
    import mujoco
    import mujoco_warp as mjw
    import warp as wp

    from leggedrl.envs.terrain.heightfield_ground import HeightfieldGround

    cfg = compose_cfg("terrain=rough", "terrain.border_geom=hfield").terrain  # full size, border as heightfields
    ground = HeightfieldGround(cfg, 1, torch.device("cpu"), torch.Generator())
    spec = mujoco.MjSpec()
    ground.add_to_spec(spec)
    foot = spec.worldbody.add_body(name="foot")
    foot.add_freejoint()
    foot.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.02, 0, 0], mass=0.1, contype=2, conaffinity=1)
    model = spec.compile()
    n = 64
    xy = torch.rand(n, 2, generator=torch.Generator().manual_seed(0)) * 22.0 - 24.0  # in the flat border
    xy[:, 1] += torch.arange(n) * 3.0  # ... spread along y: -24 ... 190 m
    qpos = torch.zeros(n, 7)
    qpos[:, :2], qpos[:, 2], qpos[:, 3] = xy, 0.02 - 0.027, 1.0
    with wp.ScopedDevice("cpu"):
        m, d = mjw.put_model(model), mjw.make_data(model, nworld=n, nconmax=8, njmax=32)
        wp.to_torch(d.qpos).copy_(qpos)
        mjw.kinematics(m, d)
        mjw.collision(m, d)
    dist = d.contact.dist.numpy()[: int(d.nacon.numpy()[0])]
    assert len(dist) >= n
    assert dist.min() > -0.03, f"contacts {np.sort(dist)[:5]} m deep for a 2.7 cm penetration"


def test_curriculum_levels_survive_a_checkpoint_round_trip(caplog):
    """A resumed rough run keeps its robots' levels (and tiles); a mismatched save is refused clearly."""
    from leggedrl.envs.legged_env import restore_ground as _restore_ground
    from leggedrl.envs.terrain.heightfield_ground import HeightfieldGround

    cfg = compose_cfg(*SMALL).terrain
    trained = HeightfieldGround(cfg, 6, torch.device("cpu"), torch.Generator().manual_seed(0))
    trained.levels = torch.tensor([2, 2, 1, 0, 2, 1])
    fresh = HeightfieldGround(cfg, 6, torch.device("cpu"), torch.Generator().manual_seed(1))
    assert not torch.equal(fresh.levels, trained.levels)
    _restore_ground(trained.state_dict(), fresh)
    assert torch.equal(fresh.levels, trained.levels)
    assert torch.equal(fresh.origins, fresh.tile_origins[trained.levels, fresh.cols])

    with pytest.raises(ValueError, match=r"outside this terrain's 0..2"):
        fresh.load_state_dict({"levels": torch.tensor([0, 1, 3, 0, 0, 0])})
    other = HeightfieldGround(cfg, 4, torch.device("cpu"), torch.Generator().manual_seed(1))
    before = other.levels.clone()
    _restore_ground(trained.state_dict(), other)  # another num_envs: fresh levels, said so
    assert torch.equal(other.levels, before)
    assert "terrain curriculum not restored" in caplog.text
    _restore_ground(None, other)  # a checkpoint from before the levels were saved: said so too
    assert torch.equal(other.levels, before)
    assert "holds no terrain levels" in caplog.text


def test_a_restored_curriculum_does_not_judge_the_episodes_its_restart_began():
    """After a resume every robot's first episode began with a staggered step counter and mostly ends by time-out
    seconds later: it leaves the level as it is. The next episode is judged again, as are a fresh run's first."""
    from leggedrl.envs.terrain.heightfield_ground import HeightfieldGround

    cfg = compose_cfg(*SMALL).terrain
    ground = HeightfieldGround(cfg, 3, torch.device("cpu"), torch.Generator().manual_seed(0))
    ground.load_state_dict({"levels": torch.tensor([2, 2, 1])})
    command = torch.tensor([[1.0, 0.0]]).expand(3, 2)  # 20 s at 1 m/s: under 10 m walked is a demotion
    stayed = ground.origins[:, :2].clone()
    ground.on_reset(torch.tensor([True, True, False]), stayed, command, 20.0)  # world 2 still runs its first
    assert ground.levels.tolist() == [2, 2, 1] and ground.unjudged.tolist() == [False, False, True]
    assert float(ground.top_episodes.sum()) == 0  # an unjudged end on the top level is no failed crossing
    ground.on_reset(torch.tensor([True, False, True]), ground.origins[:, :2].clone(), command, 20.0)
    assert ground.levels.tolist() == [1, 2, 1] and not ground.unjudged.any()  # world 0's second episode: judged

    fresh = HeightfieldGround(cfg, 3, torch.device("cpu"), torch.Generator().manual_seed(0))
    start = fresh.levels.clone()
    fresh.on_reset(torch.ones(3, dtype=torch.bool), fresh.origins[:, :2].clone(), command, 20.0)
    assert fresh.levels.tolist() == (start - 1).clamp_min(0).tolist()  # legged_gym's rule from the first episode


def test_placing_robots_on_tiles_fixes_their_origins_and_names_a_tile_off_the_grid():
    """place(): world i at tile (rows[i], cols[i]) with the curriculum off; a tile outside the grid is refused
    with the grid's size and the tiles asked for (play's tile=[row,col] comes here)."""
    from leggedrl.envs.terrain.heightfield_ground import HeightfieldGround

    ground = HeightfieldGround(compose_cfg(*SMALL).terrain, 2, torch.device("cpu"), torch.Generator())
    rows, cols = ground.grid.num_rows, ground.grid.num_cols
    ground.place(torch.tensor([rows - 1, 0]), torch.tensor([0, cols - 1]))
    assert not ground.curriculum and ground.levels.tolist() == [rows - 1, 0] and ground.cols.tolist() == [0, cols - 1]
    with pytest.raises(ValueError, match=rf"rows \[0, {rows}\) and cols \[0, {cols}\).*got rows 0..{rows}, cols 0..0"):
        ground.place(torch.tensor([0, rows]), torch.tensor([0, 0]))


def test_the_top_level_episodes_and_crossings_are_counted_per_type_and_reset_by_stats():
    """Only resets on the top level count; a crossing is the curriculum's own (farther than half a tile)."""
    from leggedrl.envs.terrain.heightfield_ground import HeightfieldGround
    from leggedrl.train import episode_metrics

    ground = HeightfieldGround(compose_cfg(*SMALL).terrain, 4, torch.device("cpu"), torch.Generator().manual_seed(0))
    ground.levels.copy_(torch.tensor([2, 2, 2, 1]))  # the top level is 2 (3 rows)
    ground.origins.copy_(ground.tile_origins[ground.levels, ground.cols])
    walked = torch.tensor([[4.5, 0.0], [1.0, 0.0], [4.5, 0.0], [4.5, 0.0]])  # worlds 0, 2 and 3 crossed
    mask = torch.tensor([True, True, False, True])  # world 2 is not being reset
    ground.on_reset(mask, ground.origins[:, :2] + walked, torch.zeros(4, 2), 20.0)

    types = [ground.grid.type_names[t] for t in ground.col_types[ground.cols].tolist()]
    stats = {k: float(v) for k, v in ground.stats().items()}
    episodes = {name: stats[f"top_level_episodes/{name}"] for name in ground.grid.type_names}
    crossed = {name: stats[f"top_level_crossed/{name}"] for name in ground.grid.type_names}
    assert sum(episodes.values()) == 2 and episodes[types[0]] >= 1 and episodes[types[1]] >= 1
    assert sum(crossed.values()) == 1 and crossed[types[0]] == 1
    metrics = episode_metrics(
        {"unstable_worlds": 0, "overflow_worlds": 0, "finished_episodes": 2, "staggered_episodes": 0, **stats}
    )
    rates = {k.rsplit("/", 1)[1]: v for k, v in metrics.items() if k.startswith("Curriculum/top_level_success/")}
    assert set(rates) == {name for name, n in episodes.items() if n > 0}  # no rate for a type without episodes
    assert sum(rates[name] * episodes[name] for name in rates) == 1
    after = ground.stats()
    assert all(float(after[f"top_level_episodes/{name}"]) == 0 for name in ground.grid.type_names)


def test_without_level_updates_robots_stay_on_the_levels_they_start_on_spread_over_all_of_them():
    """terrain.level_updates=false (the parallelism study): the curriculum's layout, robots from every level of
    level_range (max_init_level at the top), and no reset moves one, however far it walked or not; no top-level
    episode is counted, since none is judged."""
    from leggedrl.envs.terrain.heightfield_ground import HeightfieldGround

    cfg = compose_cfg(*SMALL, "terrain.max_init_level=2", "terrain.level_updates=false").terrain
    ground = HeightfieldGround(cfg, 300, torch.device("cpu"), torch.Generator().manual_seed(0))
    assert ground.curriculum and ground.grid.curriculum  # rows are still difficulties
    start, origins = ground.levels.clone(), ground.origins.clone()
    assert set(start.tolist()) == {0, 1, 2}
    walked = torch.zeros(300, 2)
    walked[::2, 0] = 4.5  # half crossed their tile, half stood still with a command to walk
    command = torch.tensor([[1.0, 0.0]]).expand(300, 2)
    ground.on_reset(torch.ones(300, dtype=torch.bool), origins[:, :2] + walked, command, 20.0)
    assert torch.equal(ground.levels, start) and torch.equal(ground.origins, origins)
    stats = ground.stats()
    assert not any(k.startswith("top_level") for k in stats)
    with_updates = compose_cfg(*SMALL, "terrain.max_init_level=2").terrain
    updated = HeightfieldGround(with_updates, 300, torch.device("cpu"), torch.Generator().manual_seed(0))
    updated.on_reset(torch.ones(300, dtype=torch.bool), updated.origins[:, :2] + walked, command, 20.0)
    assert not torch.equal(updated.levels, start)  # the same robots with the updates on do move


def test_a_checkpoint_holds_the_levels_and_resume_puts_them_back(rough_env, tmp_path):
    """train.save writes the curriculum's levels; train.restore loads them into the env (before its reset)."""
    from types import SimpleNamespace

    from leggedrl.runtime import checkpoint as ckpt
    from leggedrl.runtime.build import make_training_graph
    from leggedrl.train import restore, save

    cfg = compose_cfg(*SMALL)
    env = SimpleNamespace(base_env=rough_env)  # save/restore reach the env through base_env
    graph = make_training_graph(cfg, rough_env, torch.device("cpu"))
    saved = rough_env.ground.levels.clone()
    save(tmp_path / "model_1.pt", graph, env, cfg, 1)
    rough_env.ground.levels = (saved + 1) % 3  # what a fresh env would start from instead
    restore(ckpt.load(tmp_path / "model_1.pt"), graph, env)
    assert torch.equal(rough_env.ground.levels, saved)
    assert torch.equal(rough_env.ground.origins, rough_env.ground.tile_origins[saved, rough_env.ground.cols])
