"""vertexlight's headless lighting core: meshes, OBJ loading, lights, shading."""

from .engine import Lighting
from .error import gouraud_error
from .light import MAX_COLOR, PointLight
from .mesh import Mesh
from .obj import ObjError, load_obj
from .rig import RigError
from .shade import ShadeStats, shade
from .subdivide import subdivide

__all__ = [
    "MAX_COLOR",
    "Lighting",
    "Mesh",
    "ObjError",
    "PointLight",
    "RigError",
    "ShadeStats",
    "gouraud_error",
    "load_obj",
    "shade",
    "subdivide",
]
