"""Prints the README's Nth command of its "## Two commands" section (1: install and run the
main job, 2: install and pass the tests), so that CI runs what the README says, verbatim."""

import sys
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def commands(text: str) -> list[str]:
    """The indented code lines of the section "## Two commands", in order."""
    section = text.split("\n## Two commands\n", 1)[1].split("\n## ", 1)[0]
    return [line[4:] for line in section.splitlines() if line.startswith("    ")]


if __name__ == "__main__":
    found = commands(README.read_text())
    n = int(sys.argv[1])
    if not 1 <= n <= len(found):
        sys.exit(f"README.md's 'Two commands' has {len(found)} commands, not a number {n}")
    print(found[n - 1])
