"""Sample sets: chosen as ``btf sample`` chooses them, and their JSON files."""

import json

import numpy as np
import pytest
from conftest import cli

import sparse_btf as sb


def test_sample_equals_the_cli(abrdf_model, abrdf_samples):
    model = sb.Model.load(abrdf_model)
    ours = sb.sample(model, "alg1", budget=60, seed=3, steps=200)
    file = json.loads(abrdf_samples.read_text())
    assert ours.pairs.dtype == np.int64 and ours.pairs.shape == (60, 2)
    assert ours.pairs.tolist() == file["pairs"]
    assert ours.kappa == file["kappa"]
    assert ours.strategy == "alg1" and ours.seed == 3 and len(ours) == 60
    assert ours.cost == file["cost"]


@pytest.mark.parametrize("strategy", ["random", "greedy"])
def test_other_strategies_equal_the_cli(abrdf_model, tmp_path, strategy):
    out = tmp_path / "s.json"
    cli(
        "sample", "--model", abrdf_model, "--strategy", strategy, "--budget", 50, "--steps", 20,
        "--seed", 9, "-o", out,
    )
    model = sb.Model.load(abrdf_model)
    ours = sb.sample(model, strategy, budget=50, seed=9, steps=20)
    file = json.loads(out.read_text())
    assert ours.pairs.tolist() == file["pairs"]
    assert ours.kappa == file["kappa"]


def test_save_and_load(abrdf_model, abrdf_samples, tmp_path):
    loaded = sb.SampleSet.load(abrdf_samples)
    assert loaded.path == str(abrdf_samples)
    loaded.save(tmp_path / "again.json")
    again = json.loads((tmp_path / "again.json").read_text())
    assert again == json.loads(abrdf_samples.read_text())
    chosen = sb.sample(sb.Model.load(abrdf_model), "random", budget=50, seed=2)
    assert chosen.path is None
    chosen.save(tmp_path / "chosen.json")
    assert np.array_equal(sb.SampleSet.load(tmp_path / "chosen.json").pairs, chosen.pairs)
    assert chosen.path == str(tmp_path / "chosen.json")
