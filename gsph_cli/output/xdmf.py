"""``series.xdmf``: an XDMF 3 temporal collection over the HDF5 snapshots.

Written by hand (not meshio's TimeSeriesWriter, which stores one geometry for
all steps): every snapshot is its own Uniform grid with its own Geometry,
because the particles move.  The Polyvertex topology carries an explicit
connectivity DataItem -- without it ParaView's Xdmf3 readers build no cells
and nothing is drawn.  HDF5 paths are relative to the .xdmf file.
"""

from __future__ import annotations

from .hdf5 import DatasetInfo, SnapshotInfo
from .markup import escape, quoteattr

_ATTRIBUTE_TYPE = {(): "Scalar", (3,): "Vector", (3, 3): "Tensor"}
_NUMBER_TYPE = {"f": "Float", "i": "Int", "u": "UInt"}


def _data_item(dims: tuple[int, ...], kind: str, itemsize: int, ref: str, indent: str) -> str:
    return (f'{indent}<DataItem Dimensions="{" ".join(str(d) for d in dims)}" '
            f'NumberType="{_NUMBER_TYPE[kind]}" Precision="{itemsize}" Format="HDF">'
            f"{escape(ref)}</DataItem>\n")


def _attribute(info: DatasetInfo, n: int, h5name: str) -> str:
    atype = _ATTRIBUTE_TYPE[info.tail]
    # Tensors are stored (N, 3, 3); XDMF wants them as N x 9 components.
    dims = (n, 9) if atype == "Tensor" else (n, *info.tail)
    return (f"        <Attribute Name={quoteattr(info.name)} AttributeType=\"{atype}\" "
            f'Center="Node">\n'
            + _data_item(dims, info.kind, info.itemsize, f"{h5name}:/{info.name}",
                         "          ")
            + "        </Attribute>\n")


def grid_xml(snap: SnapshotInfo) -> str:
    """The Uniform grid of one snapshot (a fragment of the collection)."""
    h5 = snap.path.name
    n = snap.n
    parts = [
        f'      <Grid Name="{snap.path.stem}" GridType="Uniform">\n',
        f'        <Time Value="{float(snap.time)!r}"/>\n',
        f'        <Topology TopologyType="Polyvertex" NumberOfElements="{n}" '
        f'NodesPerElement="1">\n',
        _data_item((n,), "i", 8, f"{h5}:/connectivity", "          "),
        "        </Topology>\n",
        '        <Geometry GeometryType="XYZ">\n',
        _data_item((n, 3), "f", 8, f"{h5}:/position", "          "),
        "        </Geometry>\n",
    ]
    parts += [_attribute(info, n, h5) for info in snap.datasets]
    parts.append("      </Grid>\n")
    return "".join(parts)


def collection_xml(grids: list[str]) -> str:
    """The whole series.xdmf text from the per-snapshot grid fragments."""
    return ('<?xml version="1.0" encoding="utf-8"?>\n'
            '<Xdmf Version="3.0" xmlns:xi="http://www.w3.org/2001/XInclude">\n'
            "  <Domain>\n"
            '    <Grid Name="particles" GridType="Collection" CollectionType="Temporal">\n'
            + "".join(grids)
            + "    </Grid>\n"
            "  </Domain>\n"
            "</Xdmf>\n")
