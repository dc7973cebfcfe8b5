#!/usr/bin/env python3
"""Every #include in the layer folders names a header of its own layer or of a layer it links.

The table (written by throwbench_write_layer_table in cmake/Layers.cmake from the targets' links) says,
per layer folder, which folders its headers may include (its public links) and which its .cpp files may
include (public and private links), and, per source file of a target that is no layer (the executables),
which folders that file may include. Headers are named by their path from the repository root; a
relative include ("../x.hpp", or "x.hpp" found next to the including file) is refused, since it would
bypass the include paths that make an upward include fail to build.

  check_includes.py --table layers.txt --root <repository> [--expect REGEX ...]

With --expect (the self-test on tests/layering/fixture/), it passes only when the violations found are
exactly one per REGEX, each matching its own.
"""
import argparse
import pathlib
import re
import sys

ROOTS = ("problem", "integrators", "backends", "bench")
HEADER_SUFFIXES = {".hpp", ".h", ".hh", ".ipp", ".inl", ".tpp"}
SOURCE_SUFFIXES = HEADER_SUFFIXES | {".cpp", ".cc", ".cxx"}
INCLUDE = re.compile(r'^\s*#\s*include\s*([<"])([^">]+)[">]')


def read_table(path):
    folders, files = {}, {}
    for line in pathlib.Path(path).read_text().splitlines():
        kind, name, *sets = line.split("\t")
        sets = [tuple(f for f in s.split(",") if f) for s in sets]
        if kind == "folder":
            folders[name] = {"header": sets[0], "source": sets[1]}
        else:
            files[name] = sets[0]
    return folders, files


def allowed_for(rel, folders, files):
    """The folders a file may include from, or None when it belongs to no layer."""
    if rel in files:
        return files[rel]
    path = pathlib.PurePosixPath(rel)
    if path.suffix not in HEADER_SUFFIXES:  # a layer's sources: its folder's *.cpp, not below
        layer = folders.get(str(path.parent))
        return layer["source"] if layer else None
    for folder in path.parents:  # a header below a layer folder is seen through that folder
        if str(folder) in folders:
            return folders[str(folder)]["header"]
    return None


def check_file(root, path, allowed):
    rel = path.relative_to(root).as_posix()
    for number, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
        m = INCLUDE.match(line)
        if not m:
            continue
        quote, name = m.groups()
        where = f'{rel}:{number}: #include {quote}{name}{">" if quote == "<" else quote}'
        ours = name.split("/")[0] in ROOTS
        parts = name.split("/")
        if quote == '"' and (parts[0] in (".", "..") or ".." in parts or
                             (not ours and (path.parent / name).exists())):
            yield f"{where}: relative include; name the header by its path from the repository root"
        elif not ours:
            continue  # a system or third-party header
        elif not any(name.startswith(folder + "/") for folder in allowed):
            yield (f"{where}: not a header of this layer or of one it links "
                   f"(it may include from: {', '.join(allowed) or 'its own folder only'})")
        elif not (root / name).is_file():
            yield f"{where}: no such header"


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--table", required=True)
    parser.add_argument("--root", required=True, type=pathlib.Path)
    parser.add_argument("--expect", action="append", default=[])
    args = parser.parse_args()
    folders, files = read_table(args.table)
    root = args.root.resolve()

    violations, checked = [], 0
    for top in ROOTS:
        for path in sorted((root / top).rglob("*")):
            if path.suffix not in SOURCE_SUFFIXES or not path.is_file():
                continue
            rel = path.relative_to(root).as_posix()
            allowed = allowed_for(rel, folders, files)
            if allowed is None:
                violations.append(f"{rel}: in no layer folder and no target's source "
                                  "(add its folder as a layer, cmake/Layers.cmake)")
                continue
            checked += 1
            violations.extend(check_file(root, path, allowed))

    for v in violations:
        print(v)
    if args.expect:
        unmatched = [e for e in args.expect if not any(re.search(e, v) for v in violations)]
        ok = len(violations) == len(args.expect) and not unmatched
        print(f"layering self-test: {len(violations)} violations, expected {len(args.expect)}"
              + (f"; not found: {unmatched}" if unmatched else "") + ("" if ok else " -- FAILED"))
        return 0 if ok else 1
    print(f"layering: {checked} files checked, {len(violations)} violations")
    return 1 if violations else 0


if __name__ == "__main__":
    sys.exit(main())
