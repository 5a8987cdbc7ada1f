"""Models: fitting, files, and the bases as numpy arrays, checked against the command line's
model files, an independent reading of the safetensors layout, and a projection error
computed in numpy."""

import json
import struct

import numpy as np
import pytest
from conftest import CLASS, SAMPLING, SIZE, cli

import sparse_btf as sb

EPS32 = float(np.finfo(np.float32).eps)
CHANNELS = ["log_y", "u_over_y", "v_over_y"]


def safetensors(path):
    """The tensors and metadata of a safetensors file, parsed from its documented layout
    (an 8-byte little-endian header length, a JSON header, raw little-endian tensors)."""
    raw = path.read_bytes()
    (length,) = struct.unpack("<Q", raw[:8])
    header = json.loads(raw[8 : 8 + length])
    meta = header.pop("__metadata__")
    tensors = {}
    for name, t in header.items():
        assert t["dtype"] == "F32"
        start, end = t["data_offsets"]
        data = np.frombuffer(raw[8 + length + start : 8 + length + end], dtype="<f4")
        tensors[name] = data.reshape(t["shape"])
    return tensors, meta


def model11(rgb):
    """Colour model 11 of linear RGB ``[3, ...]`` in float64: ``ln(Y + ε), U/(Y + ε),
    V/(Y + ε)``, YUV by the inverse of the Bonn files' YUV → RGB matrix, Y clamped at 0."""
    yuv_to_rgb = np.array([[1.0, 0.0, 1.13983], [1.0, -0.39465, -0.58060], [1.0, 2.03211, 0.0]])
    yuv = np.tensordot(np.linalg.inv(yuv_to_rgb), rgb.astype(np.float64), axes=1)
    ye = np.maximum(yuv[0], 0.0) + 1e-5
    return np.stack([np.log(ye), yuv[1] / ye, yuv[2] / ye])


def test_fit_writes_the_cli_model_file(abrdf_model, abtf_model, tmp_path):
    abrdf = sb.fit(
        CLASS, kind="abrdf", components=(24, 16, 16), keep=48, seed=5, size=SIZE, sampling=SAMPLING
    )
    abrdf.save(tmp_path / "abrdf.safetensors")
    assert (tmp_path / "abrdf.safetensors").read_bytes() == abrdf_model.read_bytes()
    abtf = sb.fit(CLASS, "abtf", 3, 4, 40, size=SIZE, sampling=SAMPLING)
    abtf.save(tmp_path / "abtf.safetensors")
    assert (tmp_path / "abtf.safetensors").read_bytes() == abtf_model.read_bytes()
    assert abtf.path == str(tmp_path / "abtf.safetensors")


def test_bases_are_the_file_tensors(abrdf_model, abtf_model):
    for path, kind, patch in [(abrdf_model, "abrdf", 1), (abtf_model, "abtf", 3)]:
        model = sb.Model.load(path)
        tensors, meta = safetensors(path)
        assert model.kind == kind == meta["kind"]
        assert model.patch == patch == int(meta["patch"])
        assert model.materials == [f"{CLASS}{i:02}" for i in range(1, 12)]
        for c, name in enumerate(CHANNELS):
            basis = model.basis(c)
            assert basis.dtype == np.float32 and not basis.flags.writeable
            assert basis.base is model
            assert np.array_equal(basis, tensors[f"{name}.basis"])
            assert np.array_equal(model.basis(name), basis)
            assert np.array_equal(model.singular_values(name), tensors[f"{name}.singular_values"])
            assert basis.shape == (patch * patch * 19 * 19, model.components[c])
        # Directions are stored as unit vectors (z = surface normal).
        v = np.array([d["v"] for d in json.loads(meta["lights"])["directions"]])
        theta = np.degrees(np.arccos(np.clip(v[:, 2], -1, 1)))
        assert np.allclose(model.lights[:, 0], theta, atol=1e-4)
        ranges = json.loads(meta["value_range"])
        assert model.value_range == [pytest.approx(tuple(ranges[n])) for n in CHANNELS]


def test_bases_are_orthonormal_with_descending_singular_values(abrdf_model):
    model = sb.Model.load(abrdf_model)
    for c in range(3):
        u = model.basis(c).astype(np.float64)
        k = u.shape[1]
        # The library's own acceptance bound for a stored basis (btf-model, file.rs).
        assert np.abs(u.T @ u - np.eye(k)).max() <= 16 * k * EPS32
        s = model.singular_values(c)
        assert s.shape == (k,) and np.all(np.diff(s) <= 0) and s[-1] >= 0


def test_projection_error_in_numpy_equals_evaluate(abrdf_model, abrdf_samples, material):
    model = sb.Model.load(abrdf_model)
    truth = sb.read(material)
    reported = sb.evaluate(model, abrdf_samples, truth)["projection_error"]
    c, h, w, nv, nl = truth.shape
    encoded = model11(truth.data)
    for channel, name in enumerate(CHANNELS):
        # B: one column per texel, rows v·nL + l, as the basis rows of an ABRDF model.
        b = encoded[channel].reshape(h * w, nv * nl).T
        u = model.basis(channel).astype(np.float64)
        error = np.linalg.norm(u @ (u.T @ b) - b) / np.linalg.norm(b)
        n, k = u.shape
        # The library projects in f32: two products of n- and k-term sums.
        assert reported[name] == pytest.approx(error, abs=(n + k) * EPS32 * np.sqrt(k))


def test_fit_takes_btf_objects_and_files(tmp_path):
    members = [1, 4, 7]
    objects = [sb.synth(CLASS, i, SIZE, sampling=SAMPLING) for i in members]
    from_class = sb.fit(CLASS, "abrdf", components=8, keep=16, size=SIZE, sampling=SAMPLING, members=members)
    from_objects = sb.fit(objects, "abrdf", components=8, keep=16)
    for c in range(3):
        assert np.array_equal(from_objects.basis(c), from_class.basis(c))
    assert from_objects.materials == ["array00", "array01", "array02"]
    # Files, against the CLI's fit of the same files.
    files = []
    for i in members:
        path = tmp_path / f"{CLASS}{i:02}.bdi"
        cli("synth", "--class", CLASS, "--index", i, "--size", SIZE, "--sampling", SAMPLING, "-o", path)
        files.append(path)
    cli("fit", "--from", *files, "--kind", "abrdf", "--components", 8, "--keep", 16, "-o", tmp_path / "cli.safetensors")
    sb.fit(files, "abrdf", components=8, keep=16).save(tmp_path / "py.safetensors")
    assert (tmp_path / "py.safetensors").read_bytes() == (tmp_path / "cli.safetensors").read_bytes()
    # A folder is every BTF file in it.
    folder = sb.fit(str(tmp_path), "abrdf", components=8, keep=16)
    assert folder.materials == [f"{CLASS}{i:02}" for i in members]


def test_model_file_round_trip(abtf_model, tmp_path):
    model = sb.Model.load(abtf_model)
    assert model.path == str(abtf_model)
    model.save(tmp_path / "copy.safetensors")
    assert (tmp_path / "copy.safetensors").read_bytes() == abtf_model.read_bytes()
    assert model.path == str(tmp_path / "copy.safetensors")
    assert "abtf patch 3" in repr(model)
