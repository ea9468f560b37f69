#!/usr/bin/env python3
"""Checks the user documentation against the rules it is kept by; exits 1 naming each breach.

Usage (from the repository root): python3 scripts/check_docs.py

- README.md is at most 250 lines and its test command is the one .ci/run runs;
- no tracker numbers ("issue 12") in README.md, docs/, deploy/README.md, services/viewer/README.md;
- every table in docs/ lies inside a block that scripts/update_docs.py generates;
- every relative link resolves to a file, and every #anchor to a heading of it;
- no source file cites the old out-of-tree contract ("DESIGN §n"): they cite docs/design.md §n.
"""
import re
import subprocess
import sys
from pathlib import Path

USER_DOCS = [Path("README.md"), Path("deploy/README.md"), Path("services/viewer/README.md"),
             *sorted(Path("docs").glob("*.md"))]


def slug(heading: str) -> str:
    """GitHub's anchor of a heading."""
    return re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")


def headings(path: Path) -> set[str]:
    text = re.sub(r"```.*?```", "", path.read_text(encoding="utf-8"), flags=re.S)
    return {slug(line.lstrip("#")) for line in text.splitlines() if line.startswith("#")}


def main() -> int:
    errors = []
    readme = Path("README.md").read_text(encoding="utf-8")
    if readme.count("\n") > 250:
        errors.append(f"README.md: {readme.count(chr(10))} lines, at most 250")
    ci = Path(".ci/run").read_text(encoding="utf-8")
    test_cmd = next((l.strip() for l in ci.splitlines() if l.startswith("cargo test")), None)
    if not test_cmd or test_cmd not in readme:
        errors.append(f"README.md does not show .ci/run's test command `{test_cmd}`")
    for doc in USER_DOCS:
        text = doc.read_text(encoding="utf-8")
        for n, line in enumerate(text.splitlines(), 1):
            if re.search(r"issue [0-9]", line, re.I):
                errors.append(f"{doc}:{n}: a tracker number: {line.strip()[:80]}")
        for target in re.findall(r"\]\(([^)\s]+)\)", text):
            if target.startswith(("http://", "https://", "mailto:")):
                continue
            path, _, anchor = target.partition("#")
            file = (doc.parent / path).resolve() if path else doc.resolve()
            if not file.exists():
                errors.append(f"{doc}: link to a missing file: {target}")
            elif anchor and file.suffix == ".md" and anchor not in headings(file):
                errors.append(f"{doc}: link to a missing heading: {target}")
    for doc in sorted(Path("docs").glob("*.md")):
        inside = False
        for n, line in enumerate(doc.read_text(encoding="utf-8").splitlines(), 1):
            if re.match(r"<!-- generated:\w+:begin -->", line):
                inside = True
            elif re.match(r"<!-- generated:\w+:end -->", line):
                inside = False
            elif line.startswith("|") and not inside:
                errors.append(f"{doc}:{n}: a table outside a generated block")
    cited = subprocess.run(["git", "grep", "-n", "DESIGN §", "--", "*.rs", "deploy"],
                           capture_output=True, text=True).stdout.strip()
    errors += [f"cites the old contract: {line}" for line in cited.splitlines()]
    for e in errors:
        print(e, file=sys.stderr)
    print(f"check_docs: {len(USER_DOCS)} documents, {len(errors)} problem(s)")
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
