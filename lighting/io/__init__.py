"""Files in and out: mesh files of every format (load_mesh), baked exports, light rigs,
bounded reading and atomic writing."""
