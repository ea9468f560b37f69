#!/usr/bin/env python3
"""Copies the tables of a reproduction report into README.md, between the report markers.

Usage: cargo run --release -p pneuservo -- reproduce --out out/reproduce
       python3 scripts/update_readme_tables.py out/reproduce/report.md
"""
import re
import sys

BEGIN, END = "<!-- report:begin -->", "<!-- report:end -->"
report_path = sys.argv[1] if len(sys.argv) > 1 else "out/reproduce/report.md"
report = open(report_path, encoding="utf-8").read()
# Everything from the first results section up to the figures, one heading level down.
body = report[report.index("## Auto design"):report.index("## Figures")]
body = re.sub(r"^## ", "### ", body, flags=re.M).strip()
readme = open("README.md", encoding="utf-8").read()
head, rest = readme.split(BEGIN, 1)
_, tail = rest.split(END, 1)
open("README.md", "w", encoding="utf-8").write(f"{head}{BEGIN}\n{body}\n{END}{tail}")
print(f"README.md: tables from {report_path}")
