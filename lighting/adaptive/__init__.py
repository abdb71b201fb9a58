"""adaptive: the mesh refined where the measured error of vertex lighting asks for it, and its lighting."""
