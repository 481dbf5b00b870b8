"""(a) Is the SNN's action a nonlinear function of the observation? Linear-fit R^2 of the action on the
observation, under initial policies and under random parameter perturbations of the size ARS uses;
motor spike rates; gate saturation; rank of the action (n_motor bottleneck).

    python experiments/learner/probe.py      # writes results/probe.json (no training; seconds)"""
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import numpy as np
from common import make_policy, results_path

from snn.policies import SNNController


def probe(arch="NET-46", task="HalfCheetah-v4", copies=64, steps=40, scale=0.5, **kw):
    pol = make_policy(arch, task, **kw)
    rng = np.random.default_rng(1)
    th = np.stack([pol.init_params(s) + scale * rng.standard_normal(pol.n_params) for s in range(copies)])
    if arch in ("NET-46", "NET-Rand"):
        ctrl = SNNController(pol, th)
    else:
        ctrl = pol.controller(th)
    X, U, Z, V = [], [], [], []
    for t in range(steps):
        x = rng.standard_normal((copies, pol.obs_dim))
        if hasattr(ctrl, "motor"):
            z = ctrl.motor(x)
            u = __import__("snn.encoding", fromlist=["x"]).decode_actions(ctrl.p_out, ctrl.bias, z)
            Z.append(z.T.copy())
            V.append(ctrl.v.T.copy())
        else:
            u = ctrl.act(x)
        if t >= steps // 2:
            X.append(x)
            U.append(u)
    X, U = np.stack(X, 1), np.stack(U, 1)   # (copies, T, .)
    r2, rank = [], []
    for c in range(copies):
        A = np.c_[X[c], np.ones(len(X[c]))]
        coef, *_ = np.linalg.lstsq(A, U[c], rcond=None)
        res = U[c] - A @ coef
        r2.append(1 - res.var(0).sum() / max(U[c].var(0).sum(), 1e-12))
        sv = np.linalg.svd(U[c] - U[c].mean(0), compute_uv=False)
        rank.append(int((sv > 1e-3 * sv[0]).sum()) if sv[0] > 0 else 0)
    out = {"arch": arch, "kw": kw, "r2_linear_mean": float(np.mean(r2)), "action_rank_mean": float(np.mean(rank)),
           "act_dim": pol.act_dim, "sat_frac(|u|>0.99)": float((np.abs(U) > 0.99).mean()),
           "u_std": float(U.std(1).mean())}
    if Z:
        net = pol.network
        Zs = np.stack(Z[steps // 2:], 1)
        Vs = np.stack(V[steps // 2:], 1)
        out["n_motor"] = int(len(net.motor_neurons))
        out["motor_z_std_over_time"] = float(Zs.std(1).mean())
        hid = np.array([m == "li" for m in net.models])
        src = net.graph.sources
        g = 0.5 * (1 + np.tanh(0.5 * net.sigma[None, None, :] * (Vs[:, :, src] - net.mu[None, None, :])))
        gl = g[:, :, hid[src]]
        out["gate_sat_frac(g<.02|g>.98)"] = float(((gl < 0.02) | (gl > 0.98)).mean())
    return out

if __name__ == "__main__":
    res = []
    for arch in ("NET-46", "mlp", "linear"):
        for scale in (0.0, 0.03, 0.3):
            o = probe(arch, scale=scale)
            o["scale"] = scale
            res.append(o)
            print(json.dumps(o))
    results_path("probe.json").parent.mkdir(parents=True, exist_ok=True)
    results_path("probe.json").write_text(json.dumps(res, indent=1))
