"""Argument types shared by `vertexlight` and `vertexlight report`: a clear usage error for bad values."""

from __future__ import annotations

import argparse
import re
import sys
from collections.abc import Iterable
from pathlib import Path

from lighting.geometry.normals import CREASE_DEGREES
from lighting.io.files import named
from lighting.io.load import EXTENSIONS
from lighting.io.obj import NORMALS
from lighting.light import positive_finite

#: A value that argparse would take for an option because it starts with "-" (such as "-5x10"),
#: where an option never starts with a digit or a dot.
_NEGATIVE_VALUE = re.compile(r"^-[\d.]")


#: The scene argument's help, for every command that opens a mesh file.
SCENE_HELP = (
    "mesh file: OBJ (with its MTL texture), PLY, STL, OFF or glTF 2.0 (.gltf, .glb), by extension or "
    "content (default: the bundled scene)"
)
#: What --help ends with: the formats the loader reads (lighting.load_mesh).
FORMATS_EPILOG = f"Mesh formats read: {', '.join(EXTENSIONS)}."


def window_size(text: str) -> tuple[int, int]:
    """WIDTHxHEIGHT such as 1280x720, each in 1..16384."""
    try:
        width, height = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT such as 1280x720, got {text!r}") from None
    if not (0 < width <= 16384 and 0 < height <= 16384):
        raise argparse.ArgumentTypeError(f"width and height must lie in 1..16384, got {text!r}")
    return width, height


def positive_int(text: str) -> int:
    """A whole number >= 1."""
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {text!r}")
    return value


def positive_float(text: str) -> float:
    """A finite number > 0."""
    try:
        return positive_finite(text, "value")
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a finite number > 0, got {text!r}") from None


def positive_floats(text: str) -> list[float]:
    """Finite numbers > 0 separated by commas, such as 2,1,0.5."""
    try:
        return [positive_finite(item, "value") for item in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected finite numbers > 0 separated by commas (such as 2,1,0.5), got {text!r}"
        ) from None


def fail(prog: str, message: str) -> int:
    """Print `PROG: error: MESSAGE` on stderr; the exit status 2, for a command to return."""
    print(f"{prog}: error: {message}", file=sys.stderr)
    return 2


def replaced_input(written: Iterable[Path], inputs: Iterable[str | Path | None]) -> Path | None:
    """The input file (the scene, its rig or texture) that writing the `written` files would replace,
    if any (the same file through links too); None when none. A command writing over the model it
    read would leave the user only its output."""
    sources = [Path(source) for source in inputs if source is not None]
    for target in written:
        for source in sources:
            if target.is_file() and source.is_file() and target.samefile(source):
                return source
    return None


def load_failure(path: object, error: Exception) -> str:
    """The line for a scene that cannot be loaded, naming the file once (`lighting.io.files.named`)."""
    return f"cannot load {named(path, error)}"


def attach_values(argv: list[str], options: tuple[str, ...]) -> list[str]:
    """`--size -5x10` as `--size=-5x10`: argparse reads a value starting with "-" as an option
    ("expected one argument"); attached, it reaches the validator, which says what is wrong."""
    out: list[str] = []
    for arg in argv:
        if out and out[-1] in options and _NEGATIVE_VALUE.match(arg):
            out[-1] = f"{out[-1]}={arg}"
        else:
            out.append(arg)
    return out


def add_normals_option(parser: argparse.ArgumentParser) -> None:
    """--normals auto|smooth|flat, for every command: how `lighting.load_mesh` makes the normals."""
    parser.add_argument(
        "--normals",
        choices=NORMALS,
        default="auto",
        help="auto: the file's normals (OBJ: vn and s groups), and without them smooth; smooth: computed for "
        "every face whatever the file says, averaged across edges but split where faces meet at more than "
        f"{CREASE_DEGREES:g} degrees (a cube stays sharp); flat: one normal per face (default auto)",
    )
