"""``topokit power``: a pilot table with planted components gives the design brain_topokit.variance.power
computes and the intervals variance_components gives; bad tables are one-line errors (exit 2)."""

from __future__ import annotations

import re

import numpy as np
import pandas as pd
import pytest

from brain_topokit import variance
from brain_topokit.cli.main import main


def pilot(k=5, seeds=3, seed=0) -> pd.DataFrame:
    """``k`` topologies per family, a planted topology SD of 5, seed SD 10, brain 20 above the others."""
    rng = np.random.default_rng(seed)
    rows = []
    for family, mean in (("brain", 120.0), ("degree", 100.0), ("uniform", 100.0)):
        for i in range(k):
            u = rng.normal(0, 5.0)
            rows += [("T", f"{family}{i}", family, s, mean + u + rng.normal(0, 10.0)) for s in range(seeds)]
    return pd.DataFrame(rows, columns=["task", "topology", "family", "seed", "reward"])


def test_power_prints_what_the_library_computes(tmp_path, capsys):
    path = tmp_path / "pilot.csv"
    table = pilot()
    table.to_csv(path, index=False)
    assert main(["power", str(path), "--contrast", "20", "--sd-fraction", "0.1", "--draws", "50"]) == 0
    text = capsys.readouterr().out
    components = variance.variance_components(table, draws=50)["T"]
    for kind, value in (("contrast", 20.0), ("sd_fraction", 0.1)):
        p = variance.power(table, draws=50, **{kind: value})["T"]
        assert f"with {p['seeds_per_topology']} seeds per topology (at 5 topologies per family)" in text
        assert f"or {p['topologies_per_family']} topologies per family (at 3 seeds)" in text
    assert f"a between-topology SD above {components['between_topology_sd_ci'][1]:.4g}" in text
    low, high = components["contrasts"]["brain-degree"]["ci_low"], components["contrasts"]["brain-degree"]["ci_high"]
    assert f"brain-degree outside [{low:.4g}, {high:.4g}]" in text
    assert low < 20 < high  # the planted difference is inside the interval it rules out beyond
    # hand check of the contrast's seeds: the smallest n whose t-test power at 5 topologies per family is >= 0.8
    su, se = components["between_topology_sd"], components["seed_sd"]
    n = int(re.search(r"difference of 20: 80% power at level 0.05 with (\d+) seeds", text).group(1))
    assert variance.contrast_power(20, su, se, 5, n) >= 0.8 > variance.contrast_power(20, su, se, 5, n - 1) or n == 2


@pytest.mark.parametrize("change, message", [
    (lambda t: t.drop(columns="family"), "no column 'family'"),
    (lambda t: t[t.topology == "brain0"], "one topology only"),
    (lambda t: t[t.seed == 0], "one seed"),
    (lambda t: t.assign(reward=t.reward.where(t.index != 4)), "NaN"),
    (lambda t: t[~t.topology.isin(["uniform1", "uniform2", "uniform3", "uniform4"])], "'uniform' has one topology"),
])
def test_bad_tables_are_one_line_errors(tmp_path, capsys, change, message):
    path = tmp_path / "pilot.csv"
    change(pilot()).to_csv(path, index=False)
    assert main(["power", str(path), "--draws", "30"]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1 and "Traceback" not in err


@pytest.mark.parametrize("argv, message", [
    (["missing.csv"], "no such file"),
    (["empty.csv"], "cannot be read as a CSV table"),
    (["pilot.csv", "--contrast", "0"], "contrast=0.0"),
    (["pilot.csv", "--alpha", "2"], "strictly between 0 and 1"),
    (["pilot.csv", "--draws", "3"], "--draws must be 20 or more"),
])
def test_bad_options_are_one_line_errors(tmp_path, monkeypatch, capsys, argv, message):
    monkeypatch.chdir(tmp_path)
    pilot().to_csv("pilot.csv", index=False)
    (tmp_path / "empty.csv").write_text("")
    assert main(["power", *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1
