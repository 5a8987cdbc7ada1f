"""Shared fixtures: the ``btf`` command line as the independent side of every comparison,
and a small material, models and a sample set it makes (8×8 texels at the 19-direction
``hemi3x8`` sampling, so the suite runs in seconds)."""

import json
import os
import subprocess
from pathlib import Path

import numpy as np
import OpenEXR
import pytest

ROOT = Path(__file__).resolve().parents[2]
# The debug binary `cargo build -p btf-cli` builds; scripts/test-python.sh builds it first.
BTF = Path(os.environ.get("BTF_CLI", ROOT / "target" / "debug" / "btf"))

SAMPLING = "hemi3x8"
SIZE = 8
CLASS = "leather"


def cli(*args, expect_failure=False):
    """Runs ``btf ARGS`` and returns the completed process (stdout and stderr as text)."""
    if not BTF.is_file():
        pytest.fail(f"{BTF} is missing: run `cargo build -p btf-cli` (or set BTF_CLI)")
    run = subprocess.run([str(BTF), *map(str, args)], capture_output=True, text=True)
    if expect_failure:
        assert run.returncode != 0, f"btf {args} succeeded, expected an error"
    else:
        assert run.returncode == 0, f"btf {args} failed:\n{run.stderr}"
    return run


def cli_json(*args):
    """Runs ``btf ARGS --json`` and returns the parsed JSON."""
    return json.loads(cli(*args, "--json").stdout)


def read_exr(path, channels):
    """An EXR's ``channels`` as float32 ``[channel, y, x]``, decoded by OpenEXR's own library."""
    with OpenEXR.File(str(path), separate_channels=True) as f:
        found = f.channels()
        return np.stack([np.asarray(found[c].pixels, dtype=np.float32) for c in channels])


@pytest.fixture(scope="session")
def work(tmp_path_factory):
    """A folder for the session's files."""
    return tmp_path_factory.mktemp("sparse-btf")


@pytest.fixture(scope="session")
def material(work):
    """The held-out leather12 as the CLI writes it (BDI, f16 values)."""
    path = work / "leather12.bdi"
    cli("synth", "--class", CLASS, "--index", 12, "--size", SIZE, "--sampling", SAMPLING, "-o", path)
    return path


@pytest.fixture(scope="session")
def abrdf_model(work):
    """An ABRDF cluster model of leather01–11 fitted by the CLI."""
    path = work / "abrdf.safetensors"
    cli(
        "fit", "--class", CLASS, "--kind", "abrdf", "--components", "24,16,16", "--keep", 48,
        "--size", SIZE, "--sampling", SAMPLING, "--seed", 5, "-o", path,
    )
    return path


@pytest.fixture(scope="session")
def abtf_model(work):
    """An ABTF (3×3 patches) cluster model of leather01–11 fitted by the CLI."""
    path = work / "abtf.safetensors"
    cli(
        "fit", "--class", CLASS, "--kind", "abtf", "--patch", 3, "--components", 4, "--keep", 40,
        "--size", SIZE, "--sampling", SAMPLING, "-o", path,
    )
    return path


@pytest.fixture(scope="session")
def abrdf_samples(work, abrdf_model):
    """An Algorithm-1 sample set of 60 pairs for the ABRDF model, chosen by the CLI."""
    path = work / "abrdf-alg1.json"
    cli(
        "sample", "--model", abrdf_model, "--strategy", "alg1", "--budget", 60, "--steps", 200,
        "--seed", 3, "-o", path,
    )
    return path


@pytest.fixture(scope="session")
def abtf_samples(work, abtf_model):
    """A random sample set of 24 pairs for the ABTF model, chosen by the CLI."""
    path = work / "abtf-random.json"
    cli("sample", "--model", abtf_model, "--strategy", "random", "--budget", 24, "--seed", 1, "-o", path)
    return path
