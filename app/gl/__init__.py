"""Everything that calls OpenGL: the window and context, the render paths, markers, texture, screenshot, timing."""

from app.gl.glfw_library import name_bundled_library

name_bundled_library()
