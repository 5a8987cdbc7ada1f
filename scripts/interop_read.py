"""Reads a DFMF/FMF file with btf-extractor's Ubo2014 (the btf.hh loader) and dumps what it
sees as JSON, for the interop test (tests/tests/interop.rs).

    interop_read.py FILE OUT.json

Output keys:
  img_shape      btf-extractor's `img_shape` as reported: (W, H, 3) (docs/formats.md §12)
  lights, views  per index: [theta, phi] in degrees as btf-extractor computes them
                 (acos(z), atan2(y, x) mod 360, rounded to 0.1)
  angles         every key of `angles_vs_index_dict`: [tl, pl, tv, pv, light, view]
  textures       textures[view][light] = the float32 image of `_angleindex_to_image_unsafe`
                 (rows as btf-extractor returns them, i.e. flipped; pixels in BGR order)
  checked        number of (light, view) pairs also fetched through `angles_to_image` and
                 found identical to the index-based image

btf.hh aborts the whole process on a file it cannot load (docs/formats.md §12); run this in a
subprocess and treat a signal as "not loadable".
"""
import json
import sys

import numpy as np
from btf_extractor import Ubo2014


def main() -> None:
    path, out = sys.argv[1], sys.argv[2]
    btf = Ubo2014(path)
    index = btf.angles_vs_index_dict
    n_lights = 1 + max(l for l, _ in index.values())
    n_views = 1 + max(v for _, v in index.values())
    lights = [None] * n_lights
    views = [None] * n_views
    angles = []
    for (tl, pl, tv, pv), (l, v) in index.items():
        lights[l] = [tl, pl]
        views[v] = [tv, pv]
        angles.append([tl, pl, tv, pv, l, v])
    textures = [
        [btf._angleindex_to_image_unsafe(l, v).tolist() for l in range(n_lights)]
        for v in range(n_views)
    ]
    checked = 0
    for (tl, pl, tv, pv), (l, v) in index.items():
        by_angle = btf.angles_to_image(tl, pl, tv, pv)
        if not np.array_equal(by_angle, np.asarray(textures[v][l], dtype=np.float32)):
            raise SystemExit(f"angles_to_image{(tl, pl, tv, pv)} differs from index ({l}, {v})")
        checked += 1
    with open(out, "w") as f:
        json.dump(
            {
                "img_shape": list(btf.img_shape),
                "lights": lights,
                "views": views,
                "angles": angles,
                "textures": textures,
                "checked": checked,
            },
            f,
        )


if __name__ == "__main__":
    main()
