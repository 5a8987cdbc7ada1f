"""The package's surface: the type stubs match the extension exactly, everything public has
a docstring, and the worked examples of README.md and of the package docstring run."""

import ast
import inspect
import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from conftest import ROOT

import sparse_btf
import sparse_btf._native as native

STUB = Path(sparse_btf.__file__).with_name("_native.pyi")


def stub_tree():
    return ast.parse(STUB.read_text())


def stub_signature(node, drop_self):
    """(name, kind, default) of each parameter of a stub function."""
    args = node.args
    positional = args.posonlyargs + args.args
    defaults = [None] * (len(positional) - len(args.defaults)) + list(args.defaults)
    params = [
        (a.arg, "positional", inspect.Parameter.empty if d is None else ast.literal_eval(d))
        for a, d in zip(positional, defaults)
    ]
    params += [
        (a.arg, "keyword", inspect.Parameter.empty if d is None else ast.literal_eval(d))
        for a, d in zip(args.kwonlyargs, args.kw_defaults)
    ]
    return params[1:] if drop_self else params


def runtime_signature(obj):
    """The same for a function of the extension (from its text signature)."""
    kinds = {
        inspect.Parameter.POSITIONAL_ONLY: "positional",
        inspect.Parameter.POSITIONAL_OR_KEYWORD: "positional",
        inspect.Parameter.KEYWORD_ONLY: "keyword",
    }
    return [(p.name, kinds[p.kind], p.default) for p in inspect.signature(obj).parameters.values()]


def public(names):
    return {n for n in names if not n.startswith("_") or n in ("__len__", "__version__")}


def test_the_stub_names_every_public_function_class_and_member():
    tree = stub_tree()
    aliases = {t.id for node in tree.body if isinstance(node, ast.Assign) for t in node.targets}
    stubbed = {
        node.name if not isinstance(node, ast.AnnAssign) else node.target.id
        for node in tree.body
        if isinstance(node, (ast.FunctionDef, ast.ClassDef, ast.AnnAssign))
    }
    assert stubbed - aliases == public(dir(native))
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            members = {m.name for m in node.body if isinstance(m, ast.FunctionDef)}
            assert members == public(vars(getattr(native, node.name))), node.name


def test_the_stub_signatures_are_the_extension_signatures():
    for node in stub_tree().body:
        if isinstance(node, ast.FunctionDef):
            assert stub_signature(node, False) == runtime_signature(getattr(native, node.name)), node.name
        if isinstance(node, ast.ClassDef):
            cls = getattr(native, node.name)
            for member in node.body:
                if not isinstance(member, ast.FunctionDef):
                    continue
                decorators = {d.id for d in member.decorator_list if isinstance(d, ast.Name)}
                attribute = inspect.getattr_static(cls, member.name)
                where = f"{node.name}.{member.name}"
                if "property" in decorators:
                    assert inspect.isdatadescriptor(attribute), where
                elif "staticmethod" in decorators:
                    assert isinstance(attribute, staticmethod), where
                    assert stub_signature(member, False) == runtime_signature(getattr(cls, member.name)), where
                elif not member.name.startswith("__"):
                    # Both without `self`.
                    assert stub_signature(member, True) == runtime_signature(getattr(cls, member.name))[1:], where


def test_everything_public_has_a_docstring():
    for name in public(dir(native)) - {"__version__"}:
        obj = getattr(native, name)
        assert (obj.__doc__ or "").strip(), name
        if inspect.isclass(obj):
            for member in public(vars(obj)) - {"__len__"}:
                assert (inspect.getattr_static(obj, member).__doc__ or "").strip(), f"{name}.{member}"
    assert sparse_btf.tqdm_progress.__doc__ and sparse_btf.__doc__


def run_example(code, cwd):
    run = subprocess.run(
        [sys.executable, "-c", code], cwd=cwd, capture_output=True, text=True, timeout=600,
        env={**os.environ, "MPLBACKEND": "Agg", "PYTHONDONTWRITEBYTECODE": "1"},
    )
    assert run.returncode == 0, f"the example failed:\n{code}\n{run.stderr}"
    return run


def test_the_readme_example_runs(tmp_path):
    readme = (ROOT / "README.md").read_text()
    section = readme.split("\n## Python\n", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```python\n(.*?)```", section, flags=re.S)
    assert blocks, "README.md's Python section has no ```python block"
    run_example(blocks[0], tmp_path)
    png = next(tmp_path.glob("*.png"))
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_package_docstring_example_runs(tmp_path):
    doc = sparse_btf.__doc__
    example = doc.split("::\n\n", 1)[1].split("\n\n", 1)[0]
    run = run_example(textwrap.dedent(example), tmp_path)
    assert float(run.stdout) >= 0
