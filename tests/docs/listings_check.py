#!/usr/bin/env python3
"""The files a document reproduces in full are the files of the repository.

A heading of the form ### `path/to/file` followed by a fenced code block
says "this is that file": the block must be the file, byte for byte (its
final newline included). Exit 1 naming the document, its line and the first
line that differs.
"""
import argparse
import difflib
import pathlib
import re
import sys

HEADING = re.compile(r"^### `([^`]+)`\s*$")


def listings(doc):
    """(heading line number, path, block text) for each reproduced file."""
    lines = doc.read_text().splitlines(keepends=True)
    i = 0
    while i < len(lines):
        m = HEADING.match(lines[i])
        i += 1
        if not m:
            continue
        start = i
        while i < len(lines) and not lines[i].strip():
            i += 1
        if i >= len(lines) or not lines[i].startswith("```"):
            yield start, m.group(1), None
            continue
        i += 1
        body = []
        while i < len(lines) and not lines[i].startswith("```"):
            body.append(lines[i])
            i += 1
        i += 1
        yield start, m.group(1), "".join(body)


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--source", required=True, help="the repository's root")
    parser.add_argument("docs", nargs="+", help="documents, relative to --source")
    args = parser.parse_args()
    root = pathlib.Path(args.source)
    failures = checked = 0
    for name in args.docs:
        doc = root / name
        for line, path, block in listings(doc):
            target = root / path
            if not target.is_file():
                continue  # a heading that names no file of the repository
            checked += 1
            if block is None:
                print(f"{name}:{line}: `{path}` is not followed by a code block")
                failures += 1
                continue
            text = target.read_text()
            if block != text:
                diff = list(difflib.unified_diff(text.splitlines(), block.splitlines(), path, f"{name}:{line}",
                                                 lineterm="", n=1))
                print(f"{name}:{line}: the listing of `{path}` differs from the file:")
                print("\n".join(diff[:20]))
                failures += 1
    if checked == 0:
        print("no listing found: nothing checked")
        return 1
    print(f"{checked} listings checked, {failures} differ")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
