"""The physics floor of the MuJoCo tasks, side by side in one run (results: bench/results/envbatch.json).

Per task (Humanoid-v4, HumanoidStandup-v4, HalfCheetah-v5), interleaved rounds of, each on one core:

- floor: a bare loop of ``mujoco.mj_step(model, data, nstep=frame_skip)`` plus the
  ``mj_rnePostConstraint`` the observation needs (Humanoid tasks only: HalfCheetah observes qpos/qvel
  alone), pre-drawn random actions, ``env.reset()`` when unhealthy (Humanoid) or every 1000 steps;
- floor_rr: the same loop over B environments round robin (what a lockstep batch does; shows the
  cache cost of B MjData);
- batch: :class:`snn.envbatch.MujocoEnvBatch` alone (random actions, all B rows a call, resets as above);
- gym: gymnasium's own ``gym.make(env_id).step`` (wrappers included), one env, random actions;
- rollout: ARS rollouts of NET-46 (``RolloutWorker.run``, B = the task's 2N, 1000-step limit, episodes
  ending independently), training env steps per second. ``TASK:B`` measures B copies instead
  (HalfCheetah-v5:64 is bench.snn's throughput setting);
- floor_replay: the floor on the rollouts' own states: the actions of the timed rollouts' first
  episodes, recorded, replayed through the same bare loop from the same resets.

Target (issue 31): rollout >= 0.9x floor on Humanoid-v4 and HumanoidStandup-v4; HalfCheetah >= 0.8x.

Where the time goes (bench/results/envbatch.json, 2-core machine at load 4-7; a timer breakdown of
rollouts, CPU us per env step). The random-action floor is the wrong yardstick on Humanoid-v4: NET-46's
episodes keep feet on the ground (1.7 contacts a step against 0.5 under random actions), so the same
physics loop on the rollouts' own states (floor_replay) costs 1.35x the random floor (463 vs 344 us);
rollout/floor_replay is the overhead ratio (0.76). In a rollout, mj_step itself runs ~10-20% slower
than in the replay (the policy and numpy between steps evict MjData from cache). Left per env step:
the policy (~150 us a call at B = 8, ~20 us a copy as episodes end), the mass-centre einsums (~10 us),
observation copies, rewards and the loop's numpy (~30 us). HumanoidStandup: physics ~89%, policy ~4%.
HalfCheetah at its ARS default B = 4: mj_step ~46%, the policy ~30% (~90-190 us a call: a numba kernel
of ~60 us plus numpy), the batch's per-env Python and the loop's numpy the rest. At B = 64 (bench.snn's
setting) the other 38% of the issue: the policy's states (floor_replay / floor ~0.9), 64 MjData round
robin (floor_rr / floor 0.7-0.95), the policy (~3 us a copy) and ~12 us of per-env Python a step.

    python -m bench.envbatch [--seconds S] [--rounds R] [--tasks ...] [--out NAME]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from bench._common import write_results

TASKS = ("Humanoid-v4", "HumanoidStandup-v4", "HalfCheetah-v5", "HalfCheetah-v5:64")


class _Clock:
    """Wall and CPU time of this process since start: on a shared machine the CPU-time rate is the
    steadier figure (other processes take the core away, they do not make our instructions slower)."""

    def __init__(self):
        self.wall, self.cpu = time.perf_counter(), time.process_time()

    def elapsed(self) -> float:
        return time.perf_counter() - self.wall

    def rates(self, steps) -> dict:
        return {"wall": steps / (time.perf_counter() - self.wall), "cpu": steps / (time.process_time() - self.cpu)}


def _healthy(env):
    """Whether gymnasium's env is still in its healthy range (tasks that never end: always)."""
    if hasattr(env, "_healthy_z_range"):
        low, high = env._healthy_z_range
        return lambda data: low < data.qpos[2] < high
    return lambda data: True


def floor_steps_per_s(task, seconds: float, n_envs: int = 1) -> float:
    import mujoco

    envs = [task.make() for _ in range(n_envs)]
    for i, env in enumerate(envs):
        env.reset(seed=i)
    rne = type(envs[0]).__name__.startswith("Humanoid")
    healthy = _healthy(envs[0])
    sims = [(env, env.model, env.data, env.data.ctrl) for env in envs]
    frame_skip, mj_step, mj_rne = envs[0].frame_skip, mujoco.mj_step, mujoco.mj_rnePostConstraint
    actions = np.random.default_rng(0).uniform(-1, 1, (4096,) + envs[0].action_space.shape) * envs[0].action_space.high
    lengths = [0] * n_envs
    steps, contacts, clock = 0, 0, _Clock()
    while clock.elapsed() < seconds:
        for _ in range(64):
            i = steps % n_envs
            env, model, data, ctrl = sims[i]
            ctrl[:] = actions[steps % 4096]
            mj_step(model, data, nstep=frame_skip)
            if rne:
                mj_rne(model, data)
            contacts += data.ncon
            steps += 1
            lengths[i] += 1
            if not healthy(data) or lengths[i] == 1000:
                env.reset()
                lengths[i] = 0
    rates = clock.rates(steps)
    for env in envs:
        env.close()
    return {**rates, "contacts_per_step": contacts / steps}


def batch_steps_per_s(task, seconds: float, n_envs: int) -> float:
    from snn.envbatch import env_batch

    batch = env_batch(task.make)
    batch.reset(np.arange(n_envs))
    rng = np.random.default_rng(0)
    high = batch.action_space.high
    actions = [rng.uniform(-high, high, (n_envs, high.size)) for _ in range(64)]
    rows, lengths, seed = np.arange(n_envs), np.zeros(n_envs, int), n_envs
    steps, clock = 0, _Clock()
    while clock.elapsed() < seconds:
        for t in range(64):
            _, _, ended = batch.step(rows, actions[t])
            steps += n_envs
            lengths += 1
            for i in np.flatnonzero(ended | (lengths == 1000)):
                batch.envs[i].reset(seed=seed)
                seed, lengths[i] = seed + 1, 0
    rates = clock.rates(steps)
    batch.close()
    return rates


def gym_steps_per_s(task, seconds: float) -> float:
    import gymnasium as gym

    env = gym.make(task.env_id)
    env.reset(seed=0)
    actions = np.random.default_rng(0).uniform(-1, 1, (4096,) + env.action_space.shape) * env.action_space.high
    actions = actions.astype(np.float32)
    steps, clock = 0, _Clock()
    while clock.elapsed() < seconds:
        _, _, term, trunc, _ = env.step(actions[steps % 4096])
        steps += 1
        if term or trunc:
            env.reset()
    rates = clock.rates(steps)
    env.close()
    return rates


def rollout_steps_per_s(policy, task, seconds: float, n_envs: int) -> tuple[dict, float, list]:
    """(env steps/s, mean episode length, the (params, seeds) batches played) of repeated lockstep ARS
    batches, fresh perturbations each."""
    from snn.rollout import RolloutWorker

    worker = RolloutWorker(policy, task)
    rng = np.random.default_rng(0)
    theta = policy.init_params(0)
    mean, std = np.zeros(policy.obs_dim), np.ones(policy.obs_dim)
    worker.run(theta + np.zeros((n_envs, 1)), np.arange(n_envs), mean, std, max_steps=5)  # create the envs
    steps = episodes = 0
    batches = []
    clock = _Clock()
    while clock.elapsed() < seconds:
        params = theta + 0.0075 * rng.standard_normal((n_envs, policy.n_params))
        batches.append((params, np.arange(n_envs) + len(batches) * n_envs))
        out = worker.run(*batches[-1], mean, std, max_steps=1000)
        steps, episodes = steps + int(out.lengths.sum()), episodes + n_envs
    rates = clock.rates(steps)
    worker.close()
    return rates, steps / episodes, batches


def episode_actions(policy, task, batches, steps: int = 4000, group: int = 4) -> list:
    """(reset seed, actions (T, act_dim)) of the first episodes of ``batches`` (``rollout_steps_per_s``'s),
    ``steps`` env steps of them at least, played again ``group`` at a time with their actions recorded
    (a copy's episode does not depend on the batch it runs in, so these are the timed rollouts' own)."""
    from snn.rollout import RolloutWorker

    worker = RolloutWorker(policy, task)
    play, log = worker.envs.step, []

    def recording(rows, actions):
        log.append((np.array(rows), np.array(actions)))
        return play(rows, actions)

    worker.envs.step = recording
    rows = [(p, s) for params, seeds in batches for p, s in zip(params, seeds)]
    mean, std = np.zeros(policy.obs_dim), np.ones(policy.obs_dim)
    episodes, recorded = [], 0
    for start in range(0, len(rows), group):
        if recorded >= steps:
            break
        params, seeds = map(np.array, zip(*rows[start:start + group]))
        log.clear()
        worker.run(params, seeds, mean, std, max_steps=1000)
        for b, seed in enumerate(seeds):
            actions = np.array([a[r == b][0] for r, a in log if (r == b).any()])
            episodes.append((int(seed), actions))
            recorded += len(actions)
    worker.close()
    return episodes


def replay_steps_per_s(task, episodes, seconds: float) -> dict:
    """The floor on the rollouts' own states: the recorded ``episodes`` (``episode_actions``) replayed
    through the bare loop of ``floor_steps_per_s`` (``env.reset(seed)``, then ``mj_step`` (+
    ``mj_rnePostConstraint``) per recorded action), round after round for ``seconds``. A policy's
    states can cost more physics than random actions' (e.g. more contacts): this floor tells that
    apart from the rollout's own overhead."""
    import mujoco

    env = task.make()
    rne = type(env).__name__.startswith("Humanoid")
    model, data, ctrl, frame_skip = env.model, env.data, env.data.ctrl, env.frame_skip
    mj_step, mj_rne = mujoco.mj_step, mujoco.mj_rnePostConstraint
    steps, contacts, clock = 0, 0, _Clock()
    while clock.elapsed() < seconds:
        for seed, actions in episodes:
            env.reset(seed=seed)
            for action in actions:
                ctrl[:] = action
                mj_step(model, data, nstep=frame_skip)
                if rne:
                    mj_rne(model, data)
                contacts += data.ncon
            steps += len(actions)
            if clock.elapsed() >= seconds:
                break
    rates = clock.rates(steps)
    env.close()
    return {**rates, "contacts_per_step": contacts / steps}


def policy_act_us(policy, n_envs: int, repeats: int = 300) -> dict:
    """CPU microseconds of one batched NET-46 step (``controller.act``) for 1 and for ``n_envs`` copies:
    the policy's cost per env step is that over the copies still running."""
    rng = np.random.default_rng(0)
    out = {}
    for b in sorted({1, n_envs}):
        ctrl = policy.controller(policy.init_params(0) + 0.0075 * rng.standard_normal((b, policy.n_params)))
        x = rng.standard_normal((b, policy.obs_dim))
        ctrl.act(x)
        start = time.process_time()
        for _ in range(repeats):
            ctrl.act(x)
        out[f"B={b}"] = (time.process_time() - start) / repeats * 1e6
    return out


def _summary(rounds, clock: str) -> dict:
    """Medians over rounds of the rates and per-round ratios, by the ``clock`` ("cpu" or "wall")."""
    def med(values):
        return float(np.median(list(values)))

    def ratio(a, b):
        return med(r[a][clock] / r[b][clock] for r in rounds)

    return {"steps_per_s": {k: med(r[k][clock] for r in rounds)
                            for k in ("floor_mean", "floor_replay", "floor_rr", "batch", "gym", "rollout")},
            "ratio_rollout_to_floor": ratio("rollout", "floor_mean"),
            "ratio_rollout_to_floor_replay": ratio("rollout", "floor_replay"),
            "ratio_floor_replay_to_floor": ratio("floor_replay", "floor_mean"),
            "ratio_rollout_to_floor_per_round": [r["rollout"][clock] / r["floor_mean"][clock] for r in rounds],
            "ratio_rollout_to_floor_rr": ratio("rollout", "floor_rr"),
            "ratio_batch_to_floor_rr": ratio("batch", "floor_rr"),
            "ratio_floor_rr_to_floor": ratio("floor_rr", "floor_mean"),
            "ratio_gym_to_floor": ratio("gym", "floor_mean")}


def main(argv=None) -> int:
    from atlas.presets import net46
    from snn.policies import SNNPolicy
    from snn.tasks import get_task

    ap = argparse.ArgumentParser(prog="python -m bench.envbatch")
    ap.add_argument("--seconds", type=float, default=5.0, help="per measurement")
    ap.add_argument("--rounds", type=int, default=3, help="interleaved repetitions")
    ap.add_argument("--tasks", nargs="+", default=list(TASKS))
    ap.add_argument("--out", default="envbatch")
    args = ap.parse_args(argv)

    graph = net46()
    results = {"seconds_per_measurement": args.seconds, "rounds": args.rounds,
               "note": "2-core machine shared with other agents: absolute rates drift, the per-round ratios "
                       "(measured back to back) are what counts; medians over rounds. cpu: steps per CPU "
                       "second of this process (steadier under load), wall: per wall second",
               "tasks": {}}
    for name in args.tasks:
        task_name, _, size = name.partition(":")  # "task:B" measures B copies instead of the task's 2N
        task = get_task(task_name)
        n_envs = int(size) if size else 2 * task.ars_for("snn").n_directions
        policy = SNNPolicy.from_graph(graph, *task.spaces())
        rounds = []
        for _ in range(args.rounds):
            r = {"floor": floor_steps_per_s(task, args.seconds)}
            r["rollout"], r["episode_length"], batches = rollout_steps_per_s(policy, task, args.seconds, n_envs)
            r["floor_replay"] = replay_steps_per_s(task, episode_actions(policy, task, batches), args.seconds)
            r["floor_rr"] = floor_steps_per_s(task, args.seconds, n_envs)
            r["batch"] = batch_steps_per_s(task, args.seconds, n_envs)
            r["gym"] = gym_steps_per_s(task, args.seconds)
            r["floor_after"] = floor_steps_per_s(task, args.seconds)
            r["floor_mean"] = {c: (r["floor"][c] + r["floor_after"][c]) / 2 for c in ("wall", "cpu")}
            rounds.append(r)
        summary = {"batch_size": n_envs, "rne_post_constraint": task_name.startswith("Humanoid"),
                   "mean_episode_length": float(np.median([r["episode_length"] for r in rounds])),
                   "target_ratio": 0.8 if name.startswith("HalfCheetah") else 0.9}
        summary.update({c: _summary(rounds, c) for c in ("cpu", "wall")})
        summary["policy_act_cpu_us_per_call"] = policy_act_us(policy, n_envs)
        summary["floor_cpu_us_per_step"] = 1e6 / summary["cpu"]["steps_per_s"]["floor_mean"]
        summary["floor_replay_cpu_us_per_step"] = 1e6 / summary["cpu"]["steps_per_s"]["floor_replay"]
        summary["contacts_per_step"] = {k: float(np.median([r[k]["contacts_per_step"] for r in rounds]))
                                        for k in ("floor", "floor_replay")}
        results["tasks"][name] = summary
    write_results(args.out, results)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
