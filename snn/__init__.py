"""snn: compact spiking networks wired by a topokit.LayeredGraph, trained by Augmented Random Search
(Mania et al. 2018) on gymnasium MuJoCo tasks, and topologies scored by reward (Wang et al. 2024)."""

from snn.ars import ARS
from snn.errors import CheckpointError, SpecMismatchError
from snn.hillclimb import HillClimb
from snn.network import Network
from snn.neurons import NeuronConstants
from snn.parallel import Evaluator
from snn.policies import LinearPolicy, LSTMPolicy, MLPPolicy, Policy, SNNPolicy, make_baseline
from snn.rollout import EpisodeBatch, RolloutWorker
from snn.sb3 import SB3_BASELINES, train_sb3
from snn.score import ScoreTable, score
from snn.tasks import TASKS, ARSConfig, Protocol, Task, get_task
from snn.train import TrainResult, train
from snn.tune import tune

__all__ = [
    "Network", "NeuronConstants", "Policy", "SNNPolicy", "LinearPolicy", "MLPPolicy", "LSTMPolicy", "make_baseline",
    "ARS", "HillClimb", "ARSConfig", "Protocol", "Task", "TASKS", "get_task", "RolloutWorker", "EpisodeBatch",
    "Evaluator", "train", "TrainResult", "score", "ScoreTable", "train_sb3", "SB3_BASELINES", "CheckpointError", "SpecMismatchError",
    "tune",
]
