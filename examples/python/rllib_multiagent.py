"""An RLlib multi-agent PPO config on skyhaul's PettingZoo environment: the three UAV agents
share one policy (as DecRL averages its agents' weights), each learning from eq. 10.
Prints the mean ratio to Opt of the episodes' last placement after each training iteration.
Needs `pip install "ray[rllib]" torch`.

    python examples/python/rllib_multiagent.py --iterations 5
"""

from __future__ import annotations

import argparse


def main(argv=None):
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.env.wrappers.pettingzoo_env import ParallelPettingZooEnv
    from ray.tune.registry import register_env

    from skyhaul import envs

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--iterations", type=int, default=5)
    ap.add_argument("--episode-length", type=int, default=200)
    ap.add_argument("--batch", type=int, default=2000, help="train_batch_size [agent steps]")
    a = ap.parse_args(argv)

    def make(cfg):
        return ParallelPettingZooEnv(envs.parallel_env(schedule=[0], episode_length=cfg.get("episode_length", 200), reward="local"))

    register_env("skyhaul", make)
    config = (
        PPOConfig()
        .environment("skyhaul", env_config={"episode_length": a.episode_length})
        .multi_agent(policies={"uav"}, policy_mapping_fn=lambda agent_id, *args, **kw: "uav")
        .env_runners(num_env_runners=0)
        .training(train_batch_size=a.batch, minibatch_size=min(128, a.batch), lr=3e-4)
    )
    import numpy as np
    import torch

    algo = config.build_algo()
    env = envs.parallel_env(schedule=[0], episode_length=a.episode_length, reward="local")
    for it in range(a.iterations):
        algo.train()
        module = algo.get_module("uav")
        obs, infos = env.reset(seed=it)
        while env.agents:
            batch = torch.as_tensor(np.stack([obs[ag] for ag in env.agents]), dtype=torch.float32)
            logits = module.forward_inference({"obs": batch})["action_dist_inputs"]
            moves = logits.argmax(dim=-1).tolist()  # greedy
            obs, r, term, trunc, infos = env.step(dict(zip(env.agents, moves)))
        print(f"iteration {it + 1}: greedy episode ends at {100 * infos['uav1']['ratio_to_opt']:.1f} % of Opt")
    algo.stop()


if __name__ == "__main__":
    main()
