"""Write docs/export/nir_fidelity.md and .json (issue 33, part 3): the NIR export of the trained NET-46
of the committed study job record (HalfCheetah-v4, seed 0), run in snnTorch beside our kernel over
the 10 episodes of its final evaluation (:func:`snn.export.nir_fidelity`). The policy is rebuilt from
the record as the study's efficiency columns do (:func:`brain_topokit.study.efficiency.record_policy`).
Needs the export extra; about three minutes on one core.

    python tools/nir_fidelity_report.py       # from the repository root, with the package installed
"""
from __future__ import annotations

import json
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RECORD = ROOT / "docs" / "study" / "jobs" / "HalfCheetah-v4" / "NET-46"
OUT = ROOT / "docs" / "export"
COMMAND = "python tools/nir_fidelity_report.py"
EPISODES = 10


def main() -> None:
    from brain_topokit.study.efficiency import record_policy
    from brain_topokit.study.grid import paper_grid
    from brain_topokit.study.run import read_job_record
    from snn.export import nir_fidelity

    path = next(RECORD.glob("seed0-*.json"))
    record = read_job_record(path)
    protocol = record.result.config["protocol"]
    grid = paper_grid(seeds=1, steps=protocol["steps"], tasks=["HalfCheetah-v4"], architectures=["NET-46"])
    trained = record_policy(record, grid)
    with tempfile.TemporaryDirectory() as tmp:
        report = nir_fidelity(trained, EPISODES, path=Path(tmp) / "net46.nir")
    data = {"record": str(path.relative_to(ROOT)), "command": COMMAND, **report.to_dict()}
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "nir_fidelity.json").write_text(json.dumps(data, indent=1) + "\n")
    rows = "\n".join(f"| {s} | {k:.1f} | {n:.1f} | {n - k:+.1f} |"
                     for s, k, n in zip(report.seeds, report.reward_kernel, report.reward_nir))
    (OUT / "nir_fidelity.md").write_text(f"""# NIR export of NET-46 on HalfCheetah-v4: fidelity in snnTorch

The trained NET-46 of `{data['record']}` (seed 0, its final parameters and normaliser), exported by
`snn.export.to_nir` (conductance synapses linearised around the trained network's operating point,
LIF spike and reset exact, NIR time step {report.dt:g} s per unfold), written with `nir.write`, read back with
`nir.read(type_check=True)` and run by snnTorch's NIR node converter through nirtorch
(`snn.export.nir.nir_simulator`), against our kernel, over the {EPISODES} episodes of the final evaluation.
Regenerate with `{COMMAND}` (or `snn.export.nir_fidelity(trained, 10)`); the numbers are in
`nir_fidelity.json`.

**Open loop** (snnTorch fed our kernel's observations, {report.steps} steps): action RMSE
**{report.action_rmse:.3f}**, largest difference {report.action_max_abs:.3f} (actions in [-1, 1]).

**Closed loop** (each acting on its own, same reset seeds): mean reward difference (NIR − kernel)
**{report.reward_difference:+.1f}**.

| seed | kernel reward | NIR (snnTorch) reward | difference |
|---:|---:|---:|---:|
{rows}

No target: NIR has no conductance or sigmoid primitive, so no exact export of this network exists.
The NIR-exact family is `snn.policies.LIF_CURRENT` (study row `NET-46-LIF`): there the largest action
difference is below 1e-4 (tests/snn/test_export_nir.py).
""")


if __name__ == "__main__":
    main()
