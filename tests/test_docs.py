"""The docs a clone reads are true of it: the README's architecture tree names every module of
`lighting/` and `app/` and nothing that is not there, and no file cites a path outside the repository."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

from tests.builders import ROOT

README = ROOT / "README.md"
#: The packages whose every module the README's architecture tree lists.
PACKAGES = ("lighting", "app")
#: A tree entry: one or more names (`a.py, b.py` or `io/`) at the start of a line, then its description.
ENTRY = re.compile(r"[\w.]+(?:/|\.py)(?:, [\w.]+(?:/|\.py))*(?=\s|$)")
#: A relative path that climbs out of its folder, two dots and a slash first (not in the middle of a path).
CLIMBING = re.compile(r"(?<![\w./-])(?:\.\./)+\w[\w./-]*")
#: An absolute path into a developer's machine (its home or work folders), never part of a clone.
MACHINE = re.compile(r"(?<![\w.])/(?:work|home|Users|root|mnt)/[\w./+-]+")
#: A Markdown document cited by name.
DOCUMENT = re.compile(r"(?<![\w.-])[\w-]+\.md\b")
#: Test inputs (OBJ corpora, generated files): their paths are data under test, not citations.
DATA = "tests/data/"


def tree_entries(readme: str) -> set[str]:
    """The paths the README's architecture tree names ("lighting/io/obj.py", "app/gl/", ...)."""
    blocks, fenced = [], False
    for line in readme.splitlines():
        if line.startswith("```"):
            fenced = not fenced
            blocks.append([])
        elif fenced:
            blocks[-1].append(line)
    tree = next(block for block in blocks if block and block[0].startswith("lighting/ "))
    folders: list[str] = []
    entries = set()
    for line in tree:
        depth = (len(line) - len(line.lstrip(" "))) // 2
        entry = ENTRY.match(line.strip())
        if entry is None:
            continue  # a description carried over to the next line
        names = entry.group().split(", ")
        del folders[depth:]
        for name in names:
            entries.add("".join(folders) + name)
        if names[-1].endswith("/"):
            folders.append(names[-1])
    return entries


def modules(package: str) -> set[str]:
    """Every module of a package on disk, as a path from the repository root; a folder stands for its
    `__init__.py`, which need not be listed."""
    return {
        p.relative_to(ROOT).as_posix()
        for p in (ROOT / package).rglob("*.py")
        if "__pycache__" not in p.parts and p.name != "__init__.py"
    }


def repository_files() -> list[Path]:
    """The repository's files: those git tracks or would (not ignored), or without git every file outside
    hidden and build folders."""
    command = ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"]
    try:
        listed = subprocess.run(command, cwd=ROOT, capture_output=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        skipped = ("__pycache__", "build", "dist")
        return [
            p
            for p in ROOT.rglob("*")
            if p.is_file()
            and not any(
                part.startswith(".") or part in skipped or part.endswith(".egg-info")
                for part in p.relative_to(ROOT).parts
            )
        ]
    return [ROOT / name for name in listed.decode().split("\0") if name]


def outside_citations(text: str, where: Path, documents: set[str]) -> list[str]:
    """The paths `text` (the file `where`) cites that a clone does not hold: a `../` path that leaves
    the repository or names nothing, a path on a developer's machine, a Markdown document not among
    the repository's `documents` (file names)."""
    bad = []
    for path in CLIMBING.findall(text):
        target = (where.parent / path.rstrip(".")).resolve()
        if not (target.is_relative_to(ROOT) and target.exists()):
            bad.append(path)
    bad += MACHINE.findall(text)
    bad += [name for name in DOCUMENT.findall(text) if name not in documents]
    return bad


def test_the_readme_tree_lists_every_module_of_lighting_and_app():
    listed = tree_entries(README.read_text(encoding="utf-8"))
    missing = sorted(set().union(*map(modules, PACKAGES)) - listed)
    assert not missing, f"modules missing from README.md's architecture tree: {missing}"


def test_every_name_in_the_readme_tree_exists():
    listed = tree_entries(README.read_text(encoding="utf-8"))
    assert {"lighting/io/obj.py", "app/gl/", "app/ui/viewer.py", "tests/"} <= listed  # the parse sees the tree
    absent = sorted(entry for entry in listed if not (ROOT / entry).exists())
    assert not absent, f"README.md's architecture tree names what does not exist: {absent}"


def test_no_file_of_the_repository_cites_a_path_outside_it():
    files = repository_files()
    documents = {p.name for p in files if p.suffix == ".md"}
    cited = {}
    for path in files:
        name = path.relative_to(ROOT).as_posix()
        if (name.startswith(DATA) and path.suffix != ".md") or not path.is_file():
            continue
        try:
            text = path.read_text(encoding="utf-8")
        except UnicodeDecodeError:
            continue  # images and other binary files cite nothing
        if bad := outside_citations(text, path, documents):
            cited[name] = bad
    assert not cited, f"files citing paths a clone does not have: {cited}"


def test_the_citation_check_catches_a_parent_folder_a_machine_path_and_a_missing_document():
    parent = "." + "./shared/notes.txt"  # written in pieces, so this file cites none of them itself
    machine = "/" + "home/someone/notes.txt"
    document = "NOTES" + ".md"
    text = f"see {parent}, {machine} and {document}; not tests/data/obj/README.md or sub/../README.md"
    documents = {"README.md", "design.md"}
    assert outside_citations(text, README, documents) == [parent, machine, document]
    assert outside_citations("the docs: ../README.md, design.md", ROOT / "docs" / "design.md", documents) == []
