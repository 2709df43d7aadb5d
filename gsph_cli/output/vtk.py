"""VTU snapshots (via meshio) and the ``series.pvd`` ParaView collection."""

from __future__ import annotations

from pathlib import Path

import meshio
import numpy as np

from .markup import quoteattr


def write_vtu(path: Path, positions: np.ndarray, fields, compress: bool = False) -> None:
    """Write one snapshot as a VTU with one vertex cell per particle.

    ``path`` is the caller's temporary name, hence the explicit file_format.
    Binary, zlib-compressed if ``compress`` (meshio's zlib is the slowest part
    of its writer), 64-bit block headers so very large arrays are fine.
    """
    n = positions.shape[0]
    point_data = {}
    for fld in fields:
        data = fld.data
        if data.ndim == 3:  # tensor -> 9 components, row-major (xx xy xz yx ...)
            data = data.reshape(n, 9)
        point_data[fld.name] = data
    mesh = meshio.Mesh(points=positions,
                       cells=[("vertex", np.arange(n, dtype=np.int64)[:, None])],
                       point_data=point_data)
    meshio.write(str(path), mesh, file_format="vtu", binary=True, compression="zlib" if compress else None,
                 header_type="UInt64")


def pvd_xml(entries: list[tuple[float, str]]) -> str:
    """series.pvd text for (time, relative file name) entries."""
    lines = ['<?xml version="1.0"?>\n',
             '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">\n',
             "  <Collection>\n"]
    for time, name in entries:
        lines.append(f'    <DataSet timestep="{float(time)!r}" group="" part="0" '
                     f"file={quoteattr(name)}/>\n")
    lines += ["  </Collection>\n", "</VTKFile>\n"]
    return "".join(lines)
