"""snn: compact spiking networks wired by a topokit.LayeredGraph, trained by Augmented Random Search
(Mania et al. 2018) on gymnasium MuJoCo tasks, and topologies scored by reward (Wang et al. 2024).
Public names are loaded on first use (``lazy_loader``): numba and gymnasium load when they are needed."""

import lazy_loader

__getattr__, __dir__, __all__ = lazy_loader.attach(__name__, submodules=["export"], submod_attrs={
    "ars": ["ARS"],
    "efficiency": ["Efficiency", "energy_nj", "layer_macs", "measure", "sb3_layer_macs"],
    "errors": ["CheckpointError", "PolicyFileError", "RendererError", "ScoreError", "SpecMismatchError"],
    "hillclimb": ["HillClimb"],
    "jobs": ["JOB_BACKENDS", "run_jobs"],
    "network": ["Network"],
    "neurons": ["NeuronConstants"],
    "evaluator": ["ROLLOUT_BACKENDS", "Evaluator"],
    "racing": ["RaceResult", "race", "race_scores"],
    "playback": ["PlayResult", "play"],
    "policy_file": ["TrainedPolicy", "load_policy", "save_policy"],
    "policies": ["LinearPolicy", "LSTMPolicy", "MLPPolicy", "Policy", "SNNPolicy", "make_baseline"],
    "rollout": ["EpisodeBatch", "RolloutWorker"],
    "sb3": ["SB3_BASELINES", "train_sb3"],
    "scoring": ["ScoreTable", "score"],
    "tasks": ["TASKS", "ARSConfig", "Protocol", "Task", "get_task"],
    "training": ["TrainResult", "train"],
    "tuning": ["tune"],
})
