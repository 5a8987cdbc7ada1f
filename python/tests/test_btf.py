"""Btf objects: reading every form the tool reads, writing, and the array layout, each
checked against what the ``btf`` command line prints or writes."""

import io
import json
import zipfile

import numpy as np
import pytest
from conftest import SAMPLING, SIZE, cli, cli_json, read_exr

import sparse_btf as sb


def test_data_is_a_read_only_view_in_channel_y_x_view_light_order(material):
    btf = sb.read(material)
    data = btf.data
    assert data.dtype == np.float32
    assert data.shape == btf.shape == (3, SIZE, SIZE, 19, 19)
    assert btf.channels == ["R", "G", "B"]
    # No copy: the array's memory belongs to the Btf object, and stays the same.
    assert data.base is btf
    assert np.shares_memory(data, btf.data)
    assert not data.flags.writeable
    with pytest.raises(ValueError):
        data[0, 0, 0, 0, 0] = 1.0
    with pytest.raises(ValueError):
        data.setflags(write=True)
    assert np.shares_memory(btf.abrdf(3, 5), data)
    assert np.shares_memory(btf.texture(4, 7), data)


def test_abrdf_equals_the_cli_json(material):
    btf = sb.read(material)
    for x, y in [(0, 0), (3, 5), (7, 2)]:
        printed = cli_json("abrdf", material, "--texel", f"{x},{y}")
        # values[view][light][channel], linear RGB; f32 printed in shortest round-trip form.
        expected = np.asarray(printed["values"], dtype=np.float32).transpose(2, 0, 1)
        assert np.array_equal(btf.abrdf(x, y), expected)
        assert np.array_equal(btf.data[:, y, x], expected)
        assert printed["lights"] == btf.lights.shape[0] and printed["views"] == btf.views.shape[0]
        # The CLI rounds directions to what f32 radians hold; degrees agree to 1e-4°.
        assert np.allclose(printed["light_directions"], btf.lights, atol=1e-4)
        assert np.allclose(printed["view_directions"], btf.views, atol=1e-4)


def test_texture_equals_the_cli_exr(material, tmp_path):
    btf = sb.read(material)
    for light, view in [(0, 0), (5, 11), (18, 3)]:
        out = tmp_path / f"t{light}-{view}.exr"
        cli("texture", material, "--light-index", light, "--view-index", view, "-o", out)
        expected = read_exr(out, btf.channels)
        assert np.array_equal(btf.texture(light, view), expected)
        assert np.array_equal(btf.data[:, :, :, view, light], expected)


def test_crop_and_components_read_what_the_cli_converts(work, material, tmp_path):
    full = sb.read(material)
    crop = sb.read(material, crop=(2, 1, 5, 4))
    assert crop.shape == (3, 4, 5, 19, 19)
    assert np.array_equal(crop.data, full.data[:, 1:5, 2:7])
    # A factorised file read with fewer components: the CLI's conversion of the same read.
    dfmf = work / "leather12.btf"
    cli("convert", material, dfmf)
    cli("convert", dfmf, tmp_path / "k8", "--format", "exr-dir", "--components", 8)
    eight = sb.read(dfmf, components=8)
    manifest = json.loads((tmp_path / "k8" / "manifest.json").read_text())
    for entry in manifest["entries"][::37]:
        image = read_exr(tmp_path / "k8" / entry["file"], eight.channels)
        assert np.array_equal(eight.texture(entry["light_index"], entry["view_index"]), image)
    assert not np.array_equal(eight.data, sb.read(dfmf).data)


@pytest.mark.parametrize("fmt, name", [("bdi", "x.bdi"), ("dfmf", "x.btf"), ("fmf", "x.fmf")])
def test_written_files_equal_the_cli_conversion(material, tmp_path, fmt, name):
    btf = sb.read(material)
    ours, theirs = tmp_path / f"py-{name}", tmp_path / f"cli-{name}"
    btf.write(ours, format=fmt)
    cli("convert", material, theirs, "--format", fmt)
    assert ours.read_bytes() == theirs.read_bytes()


def test_exr_dir_round_trip_equals_the_cli_images(material, tmp_path):
    btf = sb.read(material)
    folder = tmp_path / "textures"
    btf.write(folder, format="exr-dir")
    manifest = json.loads((folder / "manifest.json").read_text())
    assert len(manifest["entries"]) == 19 * 19
    for entry in manifest["entries"][::23]:
        image = read_exr(folder / entry["file"], btf.channels)
        assert np.array_equal(image, btf.texture(entry["light_index"], entry["view_index"]))
    back = sb.read(folder)
    assert np.array_equal(back.data, btf.data)
    assert np.allclose(back.lights, btf.lights, atol=1e-9)


def test_ubo2003_zip_reads_as_the_cli_converts(tmp_path):
    from PIL import Image

    # A 2 × 2 archive of 6×4 JPEGs, named as UBO2003 names its members.
    rng = np.random.default_rng(0)
    archive = tmp_path / "tiny.zip"
    with zipfile.ZipFile(archive, "w") as z:
        for tl, pl in [(0, 0), (15, 90)]:
            for tv, pv in [(0, 0), (30, 180)]:
                pixels = rng.integers(0, 256, size=(4, 6, 3), dtype=np.uint8)
                buffer = io.BytesIO()
                Image.fromarray(pixels).save(buffer, format="JPEG", quality=95)
                z.writestr(f"TINY/tl{tl:03}_pl{pl:03}_tv{tv:03}_pv{pv:03}.jpg", buffer.getvalue())
    btf = sb.read(archive)
    assert btf.shape == (3, 4, 6, 2, 2)
    cli("convert", archive, tmp_path / "tiny", "--format", "exr-dir")
    manifest = json.loads((tmp_path / "tiny" / "manifest.json").read_text())
    for entry in manifest["entries"]:
        image = read_exr(tmp_path / "tiny" / entry["file"], btf.channels)
        assert np.array_equal(btf.texture(entry["light_index"], entry["view_index"]), image)


def test_from_numpy_keeps_values_and_sampling(material, tmp_path):
    btf = sb.read(material)
    doubled = sb.Btf.from_numpy(btf.data * 2, btf.lights, btf.views)
    assert np.array_equal(doubled.data, btf.data * 2)
    # hemiRxO samplings are not told by their directions (dome151 and ubo81 are, below).
    assert doubled.samplings == ("custom", "custom")
    assert np.allclose(doubled.lights, btf.lights, atol=1e-9)
    # float64 and non-contiguous input are converted; the samplings may be named.
    swapped = np.ascontiguousarray(btf.data.astype(np.float64).transpose(0, 2, 1, 3, 4))
    named = sb.Btf.from_numpy(swapped.transpose(0, 2, 1, 3, 4), SAMPLING, SAMPLING)
    assert np.array_equal(named.data, btf.data)
    path = tmp_path / "doubled.bdi"
    doubled.write(path)
    assert np.array_equal(sb.read(path).data, doubled.data.astype(np.float16).astype(np.float32))


def test_dome151_directions_keep_their_name():
    btf = sb.synth("stone", 3, 1, subsamples=1)  # the default sampling
    assert btf.samplings == ("dome151", "dome151")
    again = sb.Btf.from_numpy(btf.data, btf.lights, btf.views)
    assert again.samplings == ("dome151", "dome151")


def test_synth_equals_the_cli(material):
    btf = sb.synth("leather", 12, SIZE, sampling=SAMPLING)
    # The CLI's file is BDI: f16 values.
    assert np.array_equal(btf.data.astype(np.float16).astype(np.float32), sb.read(material).data)
