"""sparse_btf: measure a material's BTF sparsely and reconstruct the rest, on numpy arrays.

The pipeline of the ``btf`` command line as Python calls::

    import sparse_btf as sb
    truth = sb.synth("leather", 12, 16, sampling="hemi3x8")   # or sb.read("material.btf")
    model = sb.fit("leather", kind="abrdf", components=32, keep=64, size=16, sampling="hemi3x8")
    samples = sb.sample(model, "alg1", budget=96)
    images = sb.measure(truth, samples)                        # [n, channel, y, x]
    rec = sb.reconstruct(model, samples, images)               # a Btf
    print(sb.evaluate(model, samples, truth)["rgb_error"])

``Btf.data`` is a read-only float32 view ``[channel, y, x, view, light]`` (linear RGB) of
the object's memory. Long calls release the GIL, report progress to ``progress=callback``
(called as ``callback(task, done, total)``; see ``tqdm_progress``) and stop on Ctrl-C.
Errors are ``ValueError`` (bad arguments or data), ``OSError`` (files) and
``MemoryError`` (data beyond the machine's memory), with the library's message.
"""

from typing import Any, Callable

from ._native import (
    Btf,
    Model,
    SampleSet,
    __version__,
    evaluate,
    fit,
    measure,
    read,
    reconstruct,
    sample,
    synth,
)

__all__ = [
    "Btf",
    "Model",
    "SampleSet",
    "__version__",
    "evaluate",
    "fit",
    "measure",
    "read",
    "reconstruct",
    "sample",
    "synth",
    "tqdm_progress",
]


def tqdm_progress(**tqdm_options: Any) -> Callable[[str, int, int], None]:
    """A ``progress`` callback that draws one tqdm bar per task of a long call.

    ``tqdm_options`` go to each ``tqdm.tqdm`` (``leave=False``, ``file=...``); tqdm is
    imported when the first task starts, so it is needed only when this is used::

        sb.fit("gravel", progress=sb.tqdm_progress())
    """
    bar = None
    task_name = None

    def callback(task: str, done: int, total: int) -> None:
        nonlocal bar, task_name
        # A new task, or the same name begun again (its count restarts).
        if bar is None or task != task_name or done < bar.n:
            from tqdm import tqdm

            if bar is not None:
                bar.close()
            bar = tqdm(total=total or None, desc=task, **tqdm_options)
            task_name = task
        bar.update(done - bar.n)
        if total and done >= total:
            bar.close()
            bar = None

    return callback
