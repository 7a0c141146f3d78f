#!/usr/bin/env python3
"""Replace the scenario reference block of README.md with the output of `sedem help --scenario`.

Usage: update_reference.py SEDEM_BINARY README.md
"""
import os
import subprocess
import sys

BEGIN = "<!-- scenario-reference:begin"
END = "<!-- scenario-reference:end -->"


def main() -> int:
    binary, readme = sys.argv[1], sys.argv[2]
    reference = subprocess.run([binary, "help", "--scenario"], check=True, capture_output=True, text=True).stdout
    text = open(readme, encoding="utf-8").read()
    start = text.index(BEGIN)
    start = text.index("\n", start) + 1
    stop = text.index(END)
    tmp = readme + ".tmp"
    with open(tmp, "w", encoding="utf-8") as out:
        out.write(text[:start] + reference + text[stop:])
    os.replace(tmp, readme)
    print(f"{readme}: scenario reference updated")
    return 0


if __name__ == "__main__":
    sys.exit(main())
