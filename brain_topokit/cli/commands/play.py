"""``topokit play RUN --episodes 3 [--video RUN/play.mp4] [--task T]``: load a policy file (a ``topokit train``
folder or its ``policy.npz``), play noise-free episodes with the seeds of the training evaluation and print each
one's reward (:func:`snn.play`: with as many episodes as an evaluation had, they are its rewards); with
``--video``, film them with MuJoCo's offscreen renderer (EGL or OSMesa) into an MP4.
"""

from __future__ import annotations

from pathlib import Path

HELP = "play a trained policy (`topokit train`): the evaluation's episodes and rewards, optionally as a video"


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "play", help=HELP,
        description="Load RUN/policy.npz, play noise-free episodes with the training evaluation's seeds and print "
        "their rewards (the same as the evaluation's); --video films them (MuJoCo tasks, offscreen).")
    p.add_argument("path", type=Path, metavar="RUN", help="a `topokit train` folder or a policy .npz file")
    p.add_argument("--episodes", type=int, default=None,
                   help="episodes to play (default: as many as each evaluation of training had)")
    p.add_argument("--video", type=Path, default=None,
                   help="write the episodes, one after another, to this .mp4 (needs the video extra)")
    p.add_argument("--task", default=None, help="the task to play on: must be the policy's (default: the policy's)")
    p.set_defaults(run=run)


def run(args) -> int:
    from brain_topokit.cli.checks import at_least, output_file
    from snn.playback import play
    from snn.policy_file import load_policy

    if args.episodes is not None:
        at_least("--episodes", args.episodes, 1)
    if args.video is not None:
        output_file(args.video, "--video")
    trained = load_policy(args.path)
    played = play(trained, args.episodes, task=args.task, video=args.video)
    for i, (seed, reward, length) in enumerate(zip(played.seeds, played.returns, played.lengths), 1):
        print(f"episode {i} (seed {seed}): reward {reward:.4f}, {length} steps")
    line = f"mean reward {played.mean:.4f} over {len(played.returns)} episodes"
    if len(played.returns) == trained.eval_episodes and len(trained.eval_mean):
        line += f" (the final evaluation of training: {trained.final_mean:.4f})"
    print(line)
    if played.video is not None:
        print(f"video: {played.video}")
    return 0
