#!/usr/bin/env python3
"""Independent check of `seamark generate enclosure`'s files with other people's readers.

Reads every .stl and .3mf given with trimesh (STL and 3MF) and lib3mf (the 3MF Consortium's
reference library: it reports reader warnings and checks each object is manifold and oriented),
and fails unless every object is watertight with consistent winding and positive volume, and
lib3mf reads the 3MF without warnings. Outside the product: a tool, run by .ci/run in its own venv
(tools/generate/requirements.txt). Usage: check_meshes.py FILE...
"""

import sys

import lib3mf
import trimesh


def check_3mf_with_lib3mf(path):
    wrapper = lib3mf.get_wrapper()
    model = wrapper.CreateModel()
    reader = model.QueryReader("3mf")
    reader.ReadFromFile(path)
    problems = [reader.GetWarning(i)[1] if isinstance(reader.GetWarning(i), tuple) else str(reader.GetWarning(i))
                for i in range(reader.GetWarningCount())]
    names = []
    objects = model.GetMeshObjects()
    while objects.MoveNext():
        o = objects.GetCurrentMeshObject()
        names.append(o.GetName())
        if not o.IsManifoldAndOriented():
            problems.append(f"object {o.GetName()!r} is not manifold and oriented")
    return names, problems


def main(paths):
    failed = False
    for path in paths:
        loaded = trimesh.load(path)  # merges STL vertices by position, as slicers do
        meshes = loaded.geometry.values() if isinstance(loaded, trimesh.Scene) else [loaded]
        for m in meshes:
            ok = m.is_watertight and m.is_winding_consistent and m.volume > 0
            print(f"{path}: {m.metadata.get('name', '')} {len(m.faces)} triangles, watertight "
                  f"{m.is_watertight}, winding consistent {m.is_winding_consistent}, volume "
                  f"{m.volume:.0f} mm3, extents {[round(float(e), 3) for e in m.extents]}")
            failed |= not ok
        if path.endswith(".3mf"):
            names, problems = check_3mf_with_lib3mf(path)
            print(f"{path}: lib3mf objects {names}")
            for p in problems:
                print(f"{path}: lib3mf: {p}")
            failed |= bool(problems) or len(names) != 2
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main(sys.argv[1:])
