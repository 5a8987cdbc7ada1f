"""Errors arrive as Python exceptions with the library's message: OSError (its errno
subclass where the system gave one) for files, ValueError for arguments and data that do
not fit. Where the command line fails on the same input, its one-line error carries the
same message."""

import numpy as np
import pytest
from conftest import SAMPLING, cli

import sparse_btf as sb


def message(error):
    """The library's message of an exception (``strerror`` for an errno OSError)."""
    return error.strerror if isinstance(error, OSError) and error.strerror else str(error)


def test_missing_file_is_file_not_found(tmp_path):
    missing = tmp_path / "missing.bdi"
    with pytest.raises(FileNotFoundError) as caught:
        sb.read(missing)
    assert str(missing) in message(caught.value)
    assert caught.value.errno == 2
    failed = cli("abrdf", missing, "--texel", "0,0", expect_failure=True)
    assert message(caught.value) in failed.stderr


def test_a_bad_file_is_an_os_error_naming_the_byte(tmp_path):
    bad = tmp_path / "bad.bdi"
    bad.write_bytes(b"!BDIF06R2!" + b"\xff" * 64)
    with pytest.raises(OSError, match=r"bad\.bdi: .* at byte \d+") as caught:
        sb.read(bad)
    failed = cli("abrdf", bad, "--texel", "0,0", expect_failure=True)
    assert message(caught.value) in failed.stderr
    with pytest.raises(OSError):
        sb.Model.load(bad)
    (tmp_path / "bad.json").write_text("{}")
    with pytest.raises(OSError, match="not a sample-set file"):
        sb.SampleSet.load(tmp_path / "bad.json")


def test_bad_arguments_are_value_errors(material, abrdf_model, abrdf_samples, tmp_path):
    btf = sb.read(material)
    model = sb.Model.load(abrdf_model)
    with pytest.raises(ValueError, match="unknown material class"):
        sb.synth("granite", 1, 4)
    with pytest.raises(ValueError, match="unknown sampling"):
        sb.synth("stone", 1, 4, sampling="dome999")
    with pytest.raises(ValueError, match="outside"):
        btf.texture(19, 0)
    with pytest.raises(ValueError, match="outside"):
        btf.abrdf(0, 8)
    with pytest.raises(ValueError, match="outside"):
        sb.read(material, crop=(4, 4, 8, 8))
    with pytest.raises(ValueError, match="5 dimensions"):
        sb.Btf.from_numpy(np.zeros((3, 2, 2, 19)), SAMPLING, SAMPLING)
    with pytest.raises(ValueError, match="views"):
        sb.Btf.from_numpy(np.zeros((3, 2, 2, 5, 19)), SAMPLING, SAMPLING)
    with pytest.raises(ValueError, match="cannot tell the format"):
        btf.write(tmp_path / "x.png")
    with pytest.raises(ValueError, match="infeasible budget"):
        sb.sample(model, "alg1", budget=10)
    with pytest.raises(ValueError, match="unknown strategy|invalid parameter"):
        sb.sample(model, "simulated-annealing")
    with pytest.raises(ValueError, match="kind"):
        sb.fit("leather", kind="brdf")
    with pytest.raises(ValueError, match="channel"):
        model.basis(3)
    images = sb.measure(btf, abrdf_samples)
    with pytest.raises(ValueError, match="60 pairs"):
        sb.reconstruct(model, abrdf_samples, images[:10])
    with pytest.raises(ValueError, match="ridge"):
        sb.reconstruct(model, abrdf_samples, images, ridge=-1.0)
    with pytest.raises(ValueError, match="noise"):
        sb.measure(btf, abrdf_samples, noise=(-1.0, 0.0))


def test_data_that_do_not_fit_the_model_are_value_errors(abrdf_model, abrdf_samples):
    model = sb.Model.load(abrdf_model)
    other = sb.synth("stone", 1, 4, sampling="hemi2x6")
    with pytest.raises(ValueError, match="outside the 11×11"):
        sb.evaluate(model, abrdf_samples, other)
    with pytest.raises(ValueError, match="indexes"):
        sb.measure(other, abrdf_samples)


def test_unwritable_output_is_an_os_error(material, tmp_path):
    with pytest.raises(OSError):
        sb.read(material).write(tmp_path / "no" / "such" / "folder" / "x.bdi")
