"""Measuring, reconstructing and evaluating, checked against ``btf measure``,
``btf reconstruct`` and ``btf eval --json`` on the same files."""

import json

import numpy as np
import pytest
from conftest import cli, cli_json, read_exr

import sparse_btf as sb


def f16(values):
    """What a BDI file stores of float32 values (round to nearest even, as numpy)."""
    return np.asarray(values).astype(np.float16).astype(np.float32)


def measured_folder(folder, samples, channels):
    """The images of an exr-dir in the order of ``samples.pairs``, read by OpenEXR."""
    manifest = json.loads((folder / "manifest.json").read_text())
    by_pair = {(e["light_index"], e["view_index"]): e["file"] for e in manifest["entries"]}
    return np.stack([read_exr(folder / by_pair[tuple(p)], channels) for p in samples.pairs.tolist()])


@pytest.mark.parametrize("noise", [None, (1e-4, 1e-3)])
def test_measure_equals_the_cli(material, abrdf_samples, tmp_path, noise):
    folder = tmp_path / "measured"
    extra = ["--noise", f"{noise[0]},{noise[1]}", "--seed", 7] if noise else []
    cli("measure", material, "--samples", abrdf_samples, *extra, "-o", folder)
    samples = sb.SampleSet.load(abrdf_samples)
    images = sb.measure(sb.read(material), samples, noise=noise, seed=7)
    assert images.dtype == np.float32 and images.shape == (60, 3, 8, 8)
    assert np.array_equal(images, measured_folder(folder, samples, ["R", "G", "B"]))
    if noise is None:
        btf = sb.read(material)
        for i, (light, view) in enumerate(samples.pairs.tolist()):
            assert np.array_equal(images[i], btf.texture(light, view))


CASES = [
    ("abrdf", [], {}),
    ("abrdf", ["--ridge", "auto", "--seed", 4], {"ridge": "auto", "seed": 4}),
    ("abtf", [], {}),
    ("abtf", ["--ridge", "0.001"], {"ridge": 1e-3}),
    ("abtf", ["--raw"], {"raw": True}),
]


@pytest.mark.parametrize("kind, flags, options", CASES)
def test_reconstruction_from_numpy_equals_the_cli(request, material, tmp_path, kind, flags, options):
    model_path = request.getfixturevalue(f"{kind}_model")
    samples_path = request.getfixturevalue(f"{kind}_samples")
    folder = tmp_path / "measured"
    cli("measure", material, "--samples", samples_path, "-o", folder)
    out = tmp_path / "rec.bdi"
    cli(
        "reconstruct", "--model", model_path, "--samples", samples_path, "--measurements", folder,
        *flags, "-o", out,
    )
    model, samples = sb.Model.load(model_path), sb.SampleSet.load(samples_path)
    # A lab's own images: plain numpy, in the order of the sample set's pairs.
    images = np.array(measured_folder(folder, samples, ["R", "G", "B"]))
    rec = sb.reconstruct(model, samples, images, **options)
    assert rec.shape == sb.read(material).shape
    assert np.array_equal(f16(rec.data), sb.read(out).data)
    # The same from the folder itself.
    from_folder = sb.reconstruct(model, samples_path, str(folder), **options)
    assert np.array_equal(from_folder.data, rec.data)


@pytest.mark.parametrize("raw", [False, True])
def test_evaluate_equals_the_cli_json(material, abtf_model, abtf_samples, raw):
    flags = ["--raw"] if raw else []
    printed = cli_json("eval", "--model", abtf_model, "--samples", abtf_samples, material, *flags)
    ours = sb.evaluate(sb.Model.load(str(abtf_model)), str(abtf_samples), str(material), raw=raw)
    assert ours["guard"]["mode"] == ("off" if raw else "training")
    assert set(ours) == set(printed)
    printed.pop("seconds"), ours.pop("seconds")
    assert ours == printed


def test_evaluate_with_noise_and_ridge_equals_the_cli_json(material, abrdf_model, abrdf_samples):
    printed = cli_json(
        "eval", "--model", abrdf_model, "--samples", abrdf_samples, material,
        "--noise", "1e-4,1e-3", "--ridge", "auto", "--seed", 2,
    )
    model = sb.Model.load(str(abrdf_model))
    ours = sb.evaluate(model, str(abrdf_samples), sb.read(material), ridge="auto", noise=(1e-4, 1e-3), seed=2)
    printed.pop("seconds"), ours.pop("seconds")
    assert ours == printed
