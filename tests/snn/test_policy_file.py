"""snn.save_policy / snn.load_policy: an exact round trip of every field, damaged / foreign / other-version files
refused with our error, and snn.play reproducing the final evaluation of training."""

import io
import json
import warnings
import zipfile

import numpy as np
import pytest

from snn import (
    PolicyFileError,
    Protocol,
    SNNPolicy,
    TrainedPolicy,
    load_policy,
    make_baseline,
    play,
    save_policy,
    train,
)
from snn.errors import FewUpdatesWarning
from snn.policy_file import NETWORK_ARRAYS
from snn.tasks import ARSConfig
from snn.training import TrainResult
from tests.support.graphs import small_layered

TASK = "MountainCarContinuous-v0"
PROTOCOL = Protocol(steps=1200, eval_every=600, eval_episodes=3, max_episode_steps=100)
ARS = ARSConfig(2, 1, 0.02, 0.3)


def _train(policy, seed=1):
    with warnings.catch_warnings():  # a tiny budget on purpose
        warnings.simplefilter("ignore", FewUpdatesWarning)
        return train(policy, TASK, seed=seed, protocol=PROTOCOL, ars=ARS, progress=False)


@pytest.fixture(scope="module")
def trained_snn():
    policy = SNNPolicy.from_graph(small_layered(), 2, 1, train=("leak",))
    return policy, _train(policy)


@pytest.fixture()
def policy_path(trained_snn, tmp_path):
    policy, result = trained_snn
    return save_policy(result, tmp_path / "policy.npz", policy=policy)


def _acts(policy, theta, seed=0):
    x = np.random.default_rng(seed).standard_normal((5, 20, policy.obs_dim))
    ctrl = policy.controller(np.repeat(theta[None], 5, 0))
    return np.stack([ctrl.act(x[:, t]) for t in range(x.shape[1])])


def test_snn_round_trip_keeps_every_field(trained_snn, policy_path):
    policy, result = trained_snn
    back = load_policy(policy_path)
    assert isinstance(back, TrainedPolicy) and back.task == TASK and back.seed == 1
    for name in ("theta", "obs_mean", "obs_std", "eval_steps", "eval_mean", "eval_std"):
        got, want = getattr(back, name), getattr(result, name)
        assert got.dtype == want.dtype and np.array_equal(got, want), name
    assert back.theta.dtype == np.float64 and back.config == json.loads(json.dumps(result.config))
    assert back.policy.config() == policy.config() and back.final_mean == result.final_mean
    assert back.graph.to_json() == policy.network.graph.to_json()
    for name in NETWORK_ARRAYS:  # the neuron and synapse constants as simulated, dtype included
        got, want = getattr(back.policy.network, name), getattr(policy.network, name)
        assert got.dtype == want.dtype and np.array_equal(got, want), name
    assert back.policy.network.models == policy.network.models and back.policy.network.unfolds == policy.network.unfolds
    assert np.array_equal(back.policy.readout_mean, policy.readout_mean)
    assert np.array_equal(back.policy.readout_std, policy.readout_std)
    assert back.policy.train == policy.train and back.policy.layout == policy.layout
    assert np.array_equal(_acts(back.policy, back.theta), _acts(policy, result.theta))
    assert back.versions["algorithm"] == result.config["version"] and {"topokit", "gymnasium", "mujoco"} <= set(back.versions)
    assert load_policy(policy_path.parent).theta.tobytes() == back.theta.tobytes()  # a run folder works too
    again = save_policy(back, policy_path.with_name("again.npz"))  # a TrainedPolicy saves as it loaded
    assert np.array_equal(load_policy(again).theta, back.theta)


@pytest.mark.parametrize("kind", ["linear", "mlp", "lstm"])
def test_ars_baselines_round_trip(kind, tmp_path):
    policy = make_baseline(kind, 2, 1, hidden=None if kind == "linear" else 3)
    theta = np.random.default_rng(0).standard_normal(policy.n_params)
    trained = TrainedPolicy(policy, theta, np.array([0.1, -0.2]), np.array([1.5, 0.5]), TASK, seed=4,
                            config={"policy": policy.config(), "protocol": {"eval_episodes": 2}})
    back = load_policy(save_policy(trained, tmp_path / "p.npz"))
    assert back.policy.config() == policy.config() and back.seed == 4 and back.eval_episodes == 2
    assert np.array_equal(back.obs_std, trained.obs_std) and np.array_equal(_acts(back.policy, back.theta),
                                                                            _acts(policy, theta))


def test_play_equals_the_final_evaluation(trained_snn, policy_path):
    _, result = trained_snn
    played = play(load_policy(policy_path))
    assert len(played.returns) == PROTOCOL.eval_episodes
    assert played.mean == result.final_mean == result.eval_mean[-1]
    assert float(played.returns.std()) == result.final_std
    first = play(load_policy(policy_path), episodes=1)  # the first seed of the evaluation: the same episode
    assert first.seeds[0] == played.seeds[0] and first.lengths[0] == played.lengths[0]


def _rewrite(path, **members):
    """The archive at ``path`` with ``members`` replaced, its stored checksum kept (an edit by hand)."""
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    arrays.update(members)
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    path.write_bytes(buf.getvalue())


def test_truncated_file_is_refused(policy_path):
    data = policy_path.read_bytes()
    policy_path.write_bytes(data[: len(data) // 2])
    with pytest.raises(PolicyFileError, match="cannot be read as a policy file.*write it again"):
        load_policy(policy_path)


def test_edited_file_fails_its_checksum(policy_path):
    with np.load(policy_path) as data:
        theta = data["theta"].copy()
    theta[0] += 1.0
    _rewrite(policy_path, theta=theta)
    with pytest.raises(PolicyFileError, match="fails its checksum"):
        load_policy(policy_path)


def test_foreign_files_are_refused(tmp_path):
    np.savez(tmp_path / "other.npz", x=np.arange(3))
    with pytest.raises(PolicyFileError, match="is not a topokit policy file"):
        load_policy(tmp_path / "other.npz")
    (tmp_path / "text.npz").write_text('{"record": 1}')
    with pytest.raises(PolicyFileError, match="cannot be read as a policy file"):
        load_policy(tmp_path / "text.npz")
    with zipfile.ZipFile(tmp_path / "zip.npz", "w") as z:
        z.writestr("readme.txt", "hello")
    with pytest.raises(PolicyFileError):
        load_policy(tmp_path / "zip.npz")
    with pytest.raises(PolicyFileError, match="no policy file at"):
        load_policy(tmp_path / "missing")


def test_a_file_of_another_algorithm_version_is_refused(trained_snn, tmp_path, monkeypatch):
    import snn.training

    policy, result = trained_snn
    monkeypatch.setattr(snn.training, "ALGORITHM_VERSION", 99)
    path = save_policy(result, tmp_path / "p.npz", policy=policy)  # a valid file, checksum and all
    monkeypatch.undo()
    with pytest.raises(PolicyFileError, match="written by algorithm version 99, this toolkit runs version.*retrain"):
        load_policy(path)


def test_what_cannot_be_saved_is_refused(trained_snn, tmp_path):
    policy, result = trained_snn
    with pytest.raises(PolicyFileError, match="does not hold its policy"):
        save_policy(result, tmp_path / "p.npz")
    with pytest.raises(PolicyFileError, match="not the one this TrainResult trained"):
        save_policy(result, tmp_path / "p.npz", policy=make_baseline("linear", 2, 1))
    sb3 = TrainResult({"policy": {"kind": "ppo"}, "task": TASK, "seed": 0}, np.zeros(1, np.int64), np.zeros(1),
                      np.zeros(1), 0, 0, 0.0, 0, np.zeros(0), np.zeros(2), np.ones(2))
    with pytest.raises(PolicyFileError, match="SB3 baseline"):
        save_policy(sb3, tmp_path / "p.npz", policy=policy)
    with pytest.raises(PolicyFileError, match="TrainedPolicy or a TrainResult"):
        save_policy({"theta": 1}, tmp_path / "p.npz")
    assert not list(tmp_path.iterdir())
