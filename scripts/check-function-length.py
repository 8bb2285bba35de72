#!/usr/bin/env python3
"""Every function in include/ and examples/ fits in 80 lines, from its opening brace's line to
its closing brace's, so that each can be read whole. Prints the longer ones and fails.

  scripts/check-function-length.py [ROOT]
"""
import re
import subprocess
import sys

LIMIT = 80
CONTROL = re.compile(r"^(\}\s*)?(if|for|while|switch|else|do|catch|try|namespace|struct|class|"
                     r"enum|union|extern)\b")


def code(line):
    """The line without its comment and string contents, which may hold braces."""
    line = re.sub(r'"(\\.|[^"\\])*"', '""', line)
    line = re.sub(r"'(\\.|[^'\\])*'", "''", line)
    return line.split("//")[0]


def functions(lines):
    """(first line, length, header) of each function definition."""
    statement = ""
    for i, raw in enumerate(lines):
        line = code(raw).strip()
        statement = (statement + " " + line).strip()
        if not line.endswith("{"):
            if line.endswith((";", "}")) or not line:
                statement = ""
            continue
        header = re.sub(r"\[\[[^\]]*\]\]\s*", "", statement)  # attributes
        statement = ""
        if (CONTROL.match(header) or "[" in header.split("(")[0] or "=" in header.split("(")[0]
                or not re.search(r"\)\s*(const|noexcept|override|final|->[^{]*|\s)*\{$", header)
                and not re.search(r"\)\s*:.*\{$", header)):
            continue
        depth = 0
        for j in range(i, len(lines)):
            text = code(lines[j])
            depth += text.count("{") - text.count("}")
            if depth <= 0:
                break
        yield i + 1, j - i + 1, header


def main():
    root = sys.argv[1] if len(sys.argv) > 1 else "."
    files = subprocess.run(["git", "ls-files", "include", "examples"], cwd=root, check=True,
                           capture_output=True, text=True).stdout.split()
    long = []
    for name in files:
        if name.endswith((".hpp", ".cpp")):
            with open(f"{root}/{name}", encoding="utf-8") as f:
                lines = f.read().split("\n")
            long += [(n, name, first, header[:60]) for first, n, header in functions(lines)
                     if n > LIMIT]
    for n, name, first, header in sorted(long, reverse=True):
        print(f"{name}:{first}: {n} lines: {header}")
    if long:
        print(f"function lengths: {len(long)} over {LIMIT} lines", file=sys.stderr)
        return 1
    print(f"function lengths: every function in include/ and examples/ within {LIMIT} lines")
    return 0


if __name__ == "__main__":
    sys.exit(main())
