"""Everything that calls OpenGL: the window and context, the render paths, markers, texture, screenshot, timing."""
