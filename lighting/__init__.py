"""vertexlight's headless lighting core: meshes, loading (OBJ, PLY, STL, OFF, glTF), lights, shading."""

from .adaptive.lighting import AdaptiveLighting
from .adaptive.tessellation import AdaptiveTessellation
from .geometry.subdivide import subdivide
from .io.files import MeshError, MeshWarning
from .io.load import load_mesh
from .io.obj import ObjError, load_obj
from .io.rig import RigError
from .light import MAX_COLOR, PointLight
from .measuring.error import gouraud_error
from .mesh import Mesh
from .shading.engine import Lighting
from .shading.shade import ShadeStats, shade

__all__ = [
    "MAX_COLOR",
    "AdaptiveLighting",
    "AdaptiveTessellation",
    "Lighting",
    "Mesh",
    "MeshError",
    "MeshWarning",
    "ObjError",
    "PointLight",
    "RigError",
    "ShadeStats",
    "gouraud_error",
    "load_mesh",
    "load_obj",
    "shade",
    "subdivide",
]
