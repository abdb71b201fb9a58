"""The viewer's headless model: scene, camera, picking, tessellation, error watch, heat map, stats.

Imports no OpenGL, glfw or imgui (tests/test_headless.py checks it), so all of it runs and is tested without a window.
"""
