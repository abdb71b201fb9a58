"""The `vertexlight report` command: error and frame time per tessellation level, as a table and a plot."""
