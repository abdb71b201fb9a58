"""The core must stay headless: importing it pulls in no GL, windowing or GUI library."""

import subprocess
import sys


def test_importing_lighting_imports_no_gl_glfw_or_imgui():
    code = (
        "import sys, lighting\n"
        "lighting.shade\n"
        "bad = sorted(m for m in sys.modules if m.split('.')[0] in {'OpenGL', 'glfw', 'imgui_bundle', 'imgui'})\n"
        "print(','.join(bad))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""
