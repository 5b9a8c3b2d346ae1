"""The OpenCASCADE bridge: the only package of sketchwb that imports OCP.

OCP is the Python binding of OpenCASCADE that build123d and cadquery both use;
their edges wrap an ``OCP.TopoDS.TopoDS_Edge`` in the attribute ``wrapped``.
Importing this package imports OCP; importing :mod:`freecad_sketchwb` alone
does not.

Modules, by what they handle:

* :mod:`.curves` - curves and edges: core
  :class:`~sketchwb_core.bspline.BSplineCurve` <-> ``Geom_BSplineCurve``
  exactly (:func:`to_geometry`, :func:`from_geometry`), the core curve of any
  edge (:func:`convert_edge` -> :class:`EdgeConversion`), :func:`to_edge`,
  :func:`split_edge`, and :func:`as_topods_edge` / :func:`wrap_like` between
  build123d, cadquery and raw edges.
* :mod:`.shapes` - STEP, IGES and BREP files: :func:`read_shape` (the
  reader's status and failed entities checked), :func:`write_shape` (atomic,
  read back and checked, against a :func:`round_trip` of a reference shape if
  given; :class:`ReadBackError`), :func:`shape_facts`, :func:`shape_format`,
  :func:`write_curves_step`; OpenCASCADE's console messages are captured.
* :mod:`.topology` - queries on shapes: :func:`require_shape` (the null and
  type check every entry point of the bridge makes), :func:`count_topology`,
  :func:`bounding_diagonal`, :func:`edge_records` (:class:`EdgeRecord`: an
  edge with its faces), :func:`face_index_map`, :func:`face_is_valid`,
  :func:`invalid_faces`.
* :mod:`.rebuild` - rebuilding edges in shapes: :func:`rebuild_edge`
  (:class:`RebuiltEdge`: a new 3-D curve on the old vertices with a pcurve on
  each face), :func:`replace_edges`, :func:`faces_after`,
  :func:`new_edges_of_faces`, and the measures :func:`edge_gap`,
  :func:`edge_surface_distance`, :func:`surface_distances`.

Every name below is importable from here (``from freecad_sketchwb import occ;
occ.read_shape(path)``).
"""

from .curves import (
    MAX_OCC_DEGREE,
    EdgeConversion,
    as_topods_edge,
    convert_edge,
    from_geometry,
    split_edge,
    to_edge,
    to_geometry,
    wrap_like,
)
from .rebuild import (
    RebuiltEdge,
    edge_gap,
    edge_surface_distance,
    faces_after,
    new_edges_of_faces,
    rebuild_edge,
    replace_edges,
    surface_distances,
)
from .shapes import (
    SHAPE_FORMATS,
    ReadBackError,
    read_shape,
    round_trip,
    shape_facts,
    shape_format,
    write_curves_step,
    write_shape,
)
from .topology import (
    EdgeRecord,
    require_shape,
    bounding_diagonal,
    count_topology,
    edge_records,
    face_index_map,
    face_is_valid,
    invalid_faces,
)

__all__ = [
    "EdgeConversion",
    "EdgeRecord",
    "RebuiltEdge",
    "MAX_OCC_DEGREE",
    "SHAPE_FORMATS",
    "ReadBackError",
    "require_shape",
    "as_topods_edge",
    "wrap_like",
    "to_geometry",
    "from_geometry",
    "convert_edge",
    "to_edge",
    "split_edge",
    "read_shape",
    "write_shape",
    "round_trip",
    "shape_facts",
    "shape_format",
    "count_topology",
    "bounding_diagonal",
    "edge_records",
    "rebuild_edge",
    "replace_edges",
    "faces_after",
    "edge_gap",
    "edge_surface_distance",
    "surface_distances",
    "face_index_map",
    "new_edges_of_faces",
    "invalid_faces",
    "face_is_valid",
    "write_curves_step",
]
