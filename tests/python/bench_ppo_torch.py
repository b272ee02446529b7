#!/usr/bin/env python3
"""PyTorch (CPU) reference for the PPO update throughput of the Rust trainer (burn):
samples per second of one full PPO minibatch update, forward + loss + backward +
gradient clipping + Adam step, for the two actor-critics, same shapes and minibatch
sizes as the Rust side.

Usage:
    bench_ppo_torch.py [--threads N] [--seconds S] [--rounds R] [--warmup N]
                       [--case NAME ...] [--json]

Runs in the venv of launch_scripts/setup_torch_venv.sh (torch from PyPI, CPU only).

What one update is (the Rust side must time exactly this):
    1. forward of the actor-critic on the minibatch -> mean [N, 2], value [N]
    2. the PPO loss, as nodes/train/src/ppo.rs writes it (clip eps = 0.2):
         log_prob = sum_a( -0.5 ((a - mean) / exp(log_std))^2 - log_std - ln sqrt(2 pi) )
         ratio    = exp(log_prob - old_log_prob)
         policy   = mean( max(-adv * ratio, -adv * clamp(ratio, 1 - eps, 1 + eps)) )
         v_clip   = old_value + clamp(value - old_value, -eps, eps)
         value_l  = 0.5 * mean( max((value - ret)^2, (v_clip - ret)^2) )
         entropy  = sum_a( log_std + 0.5 + ln sqrt(2 pi) )   (diagonal Gaussian,
                    state-independent log_std parameter [2])
         total    = policy + 0.5 * value_l - 0.0 * entropy
       (the entropy term is built and kept in the graph, with coefficient 0.0)
    3. optimizer.zero_grad(set_to_none=True); total.backward()
    4. torch.nn.utils.clip_grad_norm_(params, 0.5)   (global L2 norm over all
       parameters, log_std included)
    5. Adam(lr 3e-4, betas (0.9, 0.999), eps 1e-5, no weight decay).step()
    6. total.item()   (the Rust trainer reads the loss back every minibatch too)
Not timed: making the inputs, the minibatch gather/select, advantage normalisation
(the advantages are drawn already standardised), the diagnostics (approx KL, clip
fraction). The inputs are random, drawn once (torch.manual_seed(0)) and reused by
every update; the weights keep changing from update to update, as in training.

Cases (all float32, N = 64 samples per minibatch, 2 actions):
  obstacle_mlp (minibatch 64):
      sensor [64, 5] -> Linear(5, 64) + tanh                            = s [64, 64]
      motion [64, 8] -> Linear(8, 64) + tanh                            = m [64, 64]
      x = cat(s, m) [64, 128]
      mean  = Linear(64, 2)(tanh(Linear(128, 64)(x)))                   [64, 2]
      value = Linear(64, 1)(tanh(Linear(128, 64)(x)))                   [64]
      log_std parameter [2].   17,669 parameters.
  pipeline_cnn_lstm (minibatch of 8 sequences x 8 steps = 64 samples):
      image [64, 1, 84, 84] -> Conv2d(1, 32, 8, stride 4) + relu         [64, 32, 20, 20]
                            -> Conv2d(32, 64, 4, stride 2) + relu        [64, 64, 9, 9]
                            -> Conv2d(64, 64, 3, stride 1) + relu        [64, 64, 7, 7]
                            -> flatten 3136 -> Linear(3136, 512) + relu  = f [64, 512]
      f reshaped [8 sequences, 8 steps, 512] (batch_first; sample i is sequence
      i // 8, step i % 8) -> LSTM(512, 64), one layer, zero initial (h, c) for each
      sequence, the whole 8-step sequence unrolled with backprop through all of it;
      its output at every step reshaped back to                          = l [64, 64]
      motion [64, 5] -> Linear(5, 64) + tanh                             = m [64, 64]
      x = cat(f, l, m) [64, 640] -> Linear(640, 64) + relu               = h [64, 64]
      mean = Linear(64, 2)(h) [64, 2];  value = Linear(64, 1)(h) [64]
      log_std parameter [2].   1,867,557 parameters (the LSTM as PyTorch counts it:
      two bias vectors, b_ih and b_hh, 4 x 64 each).
Weights: orthogonal (gain sqrt 2 on hidden layers and convolutions, 0.01 on the
mean head, 1 on the value head), zero biases, log_std -0.5 (as nodes/train);
the LSTM keeps PyTorch's default init. Timing does not depend on it.

Timing: --warmup updates (default 10) first, untimed. Then each round runs updates
back to back for at least --seconds (default 3) of wall time (perf_counter), whole
updates only; the round's rate is updates * N / elapsed. Reported per case: median
of the rounds' samples/s ("samples_per_s"), its ms per update ("ms_per_update"),
every round's samples/s ("rounds_samples_per_s"), the parameter count, torch's
version and the thread count.

Threads: torch.set_num_threads(N) and set_num_interop_threads(1), with
OMP_NUM_THREADS and MKL_NUM_THREADS set to N before torch is imported (--threads 1,
the default, or 2), and the process pinned to the first N CPUs (as the Rust side of
bench_train.sh pins its N threads), so that neither side is moved between CPUs.

Prints, with --json, one JSON object: {"torch", "threads", "seconds", "rounds",
"warmup", "cases": [{"case", "minibatch", "samples_per_s", "ms_per_update",
"rounds_samples_per_s", "updates", "parameters"}, ...]}; a short table otherwise.
Exit 2 on bad arguments.
"""
import argparse
import json
import math
import os
import statistics
import sys
import time


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--threads", type=int, default=1, choices=[1, 2],
                   help="intra-op threads (default 1)")
    p.add_argument("--seconds", type=float, default=3.0,
                   help="timed wall seconds per round and case (default 3)")
    p.add_argument("--rounds", type=int, default=5, help="rounds per case (default 5)")
    p.add_argument("--warmup", type=int, default=10,
                   help="untimed updates before the rounds (default 10)")
    p.add_argument("--case", action="append", choices=list(CASES),
                   help="run only this case (repeatable; default all)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    a = p.parse_args(argv)
    if a.seconds <= 0 or a.rounds < 1 or a.warmup < 0:
        p.error("--seconds must be > 0, --rounds >= 1, --warmup >= 0")
    return a


CASES = ["obstacle_mlp", "pipeline_cnn_lstm"]
CLIP = 0.2
VALUE_COEF = 0.5
ENTROPY_COEF = 0.0
MAX_GRAD_NORM = 0.5
LR = 3e-4
ADAM_EPS = 1e-5
INIT_LOG_STD = -0.5
HALF_LOG_2PI = 0.5 * math.log(2.0 * math.pi)
ACTIONS = 2
MINIBATCH = 64
SEQS, STEPS = 8, 8


def build(torch):
    nn = torch.nn

    def layer(m, gain):
        nn.init.orthogonal_(m.weight, gain)
        nn.init.zeros_(m.bias)
        return m

    g = math.sqrt(2.0)

    class ObstacleMlp(nn.Module):
        def __init__(self):
            super().__init__()
            self.sensor_encoder = layer(nn.Linear(5, 64), g)
            self.motion_encoder = layer(nn.Linear(8, 64), g)
            self.policy_hidden = layer(nn.Linear(128, 64), g)
            self.policy_mean = layer(nn.Linear(64, ACTIONS), 0.01)
            self.value_hidden = layer(nn.Linear(128, 64), g)
            self.value_out = layer(nn.Linear(64, 1), 1.0)
            self.log_std = nn.Parameter(torch.full((ACTIONS,), INIT_LOG_STD))

        def forward(self, sensor, motion):
            x = torch.cat([torch.tanh(self.sensor_encoder(sensor)),
                           torch.tanh(self.motion_encoder(motion))], 1)
            mean = self.policy_mean(torch.tanh(self.policy_hidden(x)))
            value = self.value_out(torch.tanh(self.value_hidden(x))).squeeze(1)
            return mean, value

    class PipelineCnnLstm(nn.Module):
        def __init__(self):
            super().__init__()
            self.conv1 = layer(nn.Conv2d(1, 32, 8, stride=4), g)
            self.conv2 = layer(nn.Conv2d(32, 64, 4, stride=2), g)
            self.conv3 = layer(nn.Conv2d(64, 64, 3, stride=1), g)
            self.cnn_fc = layer(nn.Linear(3136, 512), g)
            self.lstm = nn.LSTM(512, 64, num_layers=1, batch_first=True)
            self.motion_encoder = layer(nn.Linear(5, 64), g)
            self.shared = layer(nn.Linear(640, 64), g)
            self.policy_mean = layer(nn.Linear(64, ACTIONS), 0.01)
            self.value_out = layer(nn.Linear(64, 1), 1.0)
            self.log_std = nn.Parameter(torch.full((ACTIONS,), INIT_LOG_STD))

        def forward(self, image, motion):
            x = torch.relu(self.conv1(image))
            x = torch.relu(self.conv2(x))
            x = torch.relu(self.conv3(x))
            f = torch.relu(self.cnn_fc(x.flatten(1)))                 # [64, 512]
            out, _ = self.lstm(f.reshape(SEQS, STEPS, 512))           # zero (h0, c0)
            lf = out.reshape(SEQS * STEPS, 64)                        # [64, 64]
            m = torch.tanh(self.motion_encoder(motion))               # [64, 64]
            h = torch.relu(self.shared(torch.cat([f, lf, m], 1)))     # [64, 64]
            return self.policy_mean(h), self.value_out(h).squeeze(1)

    return {"obstacle_mlp": ObstacleMlp, "pipeline_cnn_lstm": PipelineCnnLstm}


def make_case(torch, name):
    torch.manual_seed(0)
    net = build(torch)[name]()
    gen = torch.Generator().manual_seed(1)
    n = MINIBATCH

    def rand(*shape):
        return torch.randn(*shape, generator=gen)

    if name == "obstacle_mlp":
        obs = (rand(n, 5), rand(n, 8))
    else:
        obs = (torch.rand(n, 1, 84, 84, generator=gen), rand(n, 5))
    actions = rand(n, ACTIONS)
    with torch.no_grad():
        mean, value = net(*obs)
        old_log_prob = log_prob(torch, actions, mean, net.log_std)
        # Perturbed old values, so the value clip is active for some samples.
        old_value = value + 0.3 * rand(n)
    advantages = rand(n)
    advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
    returns = old_value + rand(n)
    batch = (obs, actions, old_log_prob, advantages, returns, old_value)
    opt = torch.optim.Adam(net.parameters(), lr=LR, eps=ADAM_EPS)
    return net, opt, batch


def log_prob(torch, actions, mean, log_std):
    ls = log_std.unsqueeze(0)
    z = (actions - mean) / torch.exp(ls)
    return (-0.5 * z.pow(2) - ls - HALF_LOG_2PI).sum(1)


def ppo_loss(torch, mean, log_std, value, actions, old_log_prob, adv, returns, old_value):
    ratio = torch.exp(log_prob(torch, actions, mean, log_std) - old_log_prob)
    policy = torch.max(-adv * ratio, -adv * ratio.clamp(1.0 - CLIP, 1.0 + CLIP)).mean()
    v_clipped = old_value + (value - old_value).clamp(-CLIP, CLIP)
    value_loss = 0.5 * torch.max((value - returns).pow(2),
                                 (v_clipped - returns).pow(2)).mean()
    entropy = (log_std + (0.5 + HALF_LOG_2PI)).sum()
    return policy + VALUE_COEF * value_loss - ENTROPY_COEF * entropy


def make_update(torch, net, opt, batch):
    obs, actions, old_log_prob, adv, returns, old_value = batch
    params = list(net.parameters())

    def update():
        mean, value = net(*obs)
        total = ppo_loss(torch, mean, net.log_std, value, actions, old_log_prob, adv,
                         returns, old_value)
        opt.zero_grad(set_to_none=True)
        total.backward()
        torch.nn.utils.clip_grad_norm_(params, MAX_GRAD_NORM)
        opt.step()
        return total.item()

    return update


def run_case(torch, name, a):
    net, opt, batch = make_case(torch, name)
    update = make_update(torch, net, opt, batch)
    for _ in range(a.warmup):
        update()
    rates, updates = [], 0
    for _ in range(a.rounds):
        k = 0
        t0 = time.perf_counter()
        while True:
            loss = update()
            k += 1
            el = time.perf_counter() - t0
            if el >= a.seconds:
                break
        if not math.isfinite(loss):
            raise SystemExit(f"bench_ppo_torch: {name}: loss is {loss}")
        rates.append(k * MINIBATCH / el)
        updates += k
    med = statistics.median(rates)
    return {
        "case": name,
        "minibatch": MINIBATCH,
        "samples_per_s": round(med, 1),
        "ms_per_update": round(1000.0 * MINIBATCH / med, 4),
        "rounds_samples_per_s": [round(r, 1) for r in rates],
        "updates": updates,
        "parameters": sum(p.numel() for p in net.parameters()),
    }


def main(argv):
    a = parse_args(argv)
    for var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[var] = str(a.threads)
    cpus = sorted(os.sched_getaffinity(0))[: a.threads]
    os.sched_setaffinity(0, cpus)
    import torch  # after the thread variables

    torch.set_num_threads(a.threads)
    try:
        torch.set_num_interop_threads(1)
    except RuntimeError:
        pass  # already set (only possible before any parallel work)
    cases = [run_case(torch, c, a) for c in (a.case or CASES)]
    out = {
        "torch": torch.__version__,
        "threads": torch.get_num_threads(),
        "seconds": a.seconds,
        "rounds": a.rounds,
        "warmup": a.warmup,
        "cases": cases,
    }
    if a.json:
        print(json.dumps(out))
    else:
        print(f"torch {out['torch']}, {out['threads']} thread(s), "
              f"{a.rounds} round(s) x {a.seconds} s")
        for c in cases:
            print(f"  {c['case']:<18} {c['samples_per_s']:>10.1f} samples/s "
                  f"{c['ms_per_update']:>9.3f} ms/update  {c['parameters']:>9} params")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
