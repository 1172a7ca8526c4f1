"""Times the two figures `rhyloc bench` reports for learning, in the Python tools they replace.

    pip install torch --index-url https://download.pytorch.org/whl/cpu
    pip install onnxruntime onnx
    python3 scripts/peer_ppo_bench.py assets/policies/rhy_inc.onnx

(the ONNX file is the shipped policy's, as `rhyloc export --policy FILE --onnx OUT.onnx` writes it).

`ppo_update_s`: one PPO update in PyTorch the way rsl_rl's `PPO.update` does it, at the sizes
`rhyloc bench` uses (`src/bench.rs`, `ppo_figures`): 32 steps x 1024 environments of random
data, observation 60, action 16, actor and critic 256-256 ELU with a learned state-independent
std, 5 epochs of 4 minibatches, Adam at 3.5e-4 with the KL-adaptive rate (desired KL 0.015),
clip 0.2, clipped value loss with coefficient 1, entropy 0.0025, gradient norm clipped at 1.
Median of 3 updates after one warm-up, on 1 and on 2 threads.

`policy_infer_us`: one observation through an exported policy in onnxruntime's CPU provider,
batch 1, median of 2000 calls after 200 warm-up calls, one intra-op thread.
"""
import statistics
import sys
import time

import numpy as np
import torch
from torch import nn

OBS, ACT, STEPS, ENVS = 60, 16, 32, 1024
HIDDEN = (256, 256)
EPOCHS, MINIBATCHES = 5, 4
LR, DESIRED_KL, CLIP, VALUE_COEF, ENTROPY_COEF, MAX_GRAD_NORM = 3.5e-4, 0.015, 0.2, 1.0, 0.0025, 1.0


def mlp(out):
    layers, width = [], OBS
    for h in HIDDEN:
        layers += [nn.Linear(width, h), nn.ELU()]
        width = h
    layers.append(nn.Linear(width, out))
    return nn.Sequential(*layers)


class ActorCritic(nn.Module):
    def __init__(self):
        super().__init__()
        self.actor, self.critic = mlp(ACT), mlp(1)
        self.std = nn.Parameter(torch.ones(ACT))


def update(ac, opt, buf, lr):
    """rsl_rl's PPO.update, trimmed to what rhyloc's update computes."""
    n = STEPS * ENVS
    mb = n // MINIBATCHES
    for _ in range(EPOCHS):
        order = torch.randperm(n)
        for k in range(MINIBATCHES):
            i = order[k * mb:(k + 1) * mb]
            obs, act, old_mu, old_sigma = buf["obs"][i], buf["act"][i], buf["mu"][i], buf["sigma"][i]
            mu = ac.actor(obs)
            sigma = ac.std.expand_as(mu)
            dist = torch.distributions.Normal(mu, sigma)
            logp = dist.log_prob(act).sum(-1)
            value = ac.critic(obs).squeeze(-1)
            entropy = dist.entropy().sum(-1)
            with torch.no_grad():
                kl = torch.sum(torch.log(sigma / old_sigma + 1e-5)
                               + (old_sigma.square() + (old_mu - mu).square()) / (2.0 * sigma.square())
                               - 0.5, dim=-1).mean().item()
                if kl > 2.0 * DESIRED_KL:
                    lr = max(1e-5, lr / 1.5)
                elif 0.0 < kl < DESIRED_KL / 2.0:
                    lr = min(1e-2, lr * 1.5)
                for g in opt.param_groups:
                    g["lr"] = lr
            ratio = torch.exp(logp - buf["logp"][i])
            adv = buf["adv"][i]
            surrogate = torch.max(-adv * ratio, -adv * ratio.clamp(1.0 - CLIP, 1.0 + CLIP)).mean()
            v_old, ret = buf["value"][i], buf["ret"][i]
            v_clipped = v_old + (value - v_old).clamp(-CLIP, CLIP)
            value_loss = torch.max((value - ret).square(), (v_clipped - ret).square()).mean()
            loss = surrogate + VALUE_COEF * value_loss - ENTROPY_COEF * entropy.mean()
            opt.zero_grad()
            loss.backward()
            nn.utils.clip_grad_norm_(ac.parameters(), MAX_GRAD_NORM)
            opt.step()
    return lr


def ppo_update_s(threads):
    torch.set_num_threads(threads)
    torch.manual_seed(0)
    n = STEPS * ENVS
    u = lambda *shape: torch.rand(*shape) * 2.0 - 1.0
    buf = {"obs": u(n, OBS), "act": u(n, ACT), "mu": u(n, ACT), "sigma": torch.ones(n, ACT),
           "value": u(n), "ret": u(n), "adv": u(n), "logp": -20.0 + u(n)}
    ac = ActorCritic()
    opt = torch.optim.Adam(ac.parameters(), lr=LR)
    lr = update(ac, opt, buf, LR)
    times = []
    for _ in range(3):
        t = time.perf_counter()
        lr = update(ac, opt, buf, lr)
        times.append(time.perf_counter() - t)
    return statistics.median(times), min(times), max(times)


def policy_infer_us(path):
    import onnxruntime as ort
    opts = ort.SessionOptions()
    opts.intra_op_num_threads = 1
    sess = ort.InferenceSession(path, opts, providers=["CPUExecutionProvider"])
    obs = np.sin(np.arange(OBS, dtype=np.float32) * 0.37)[None, :]
    for _ in range(200):
        sess.run(["action"], {"obs": obs})
    times = []
    for _ in range(2000):
        t = time.perf_counter()
        sess.run(["action"], {"obs": obs})
        times.append((time.perf_counter() - t) * 1e6)
    return statistics.median(times), min(times), max(times)


if __name__ == "__main__":
    print(f"torch {torch.__version__}")
    for threads in (1, 2):
        med, lo, hi = ppo_update_s(threads)
        print(f"ppo_update_s, {threads} thread(s): median {med:.2f} s (range {lo:.2f}-{hi:.2f}, 3 updates)")
    if len(sys.argv) > 1:
        import onnxruntime as ort
        med, lo, hi = policy_infer_us(sys.argv[1])
        print(f"onnxruntime {ort.__version__} policy_infer_us: median {med:.1f} us (min {lo:.1f}, max {hi:.1f}, 2000 calls)")
