"""``make bench`` (last step): paste the benchmark tables into ``docs/benchmarks.md``.

Each ``make bench-*`` target writes its table to ``build/bench/<name>.txt``;
this replaces the block between ``<!-- bench:<name> -->`` and
``<!-- /bench:<name> -->`` in the document with that text (in a code fence),
so its tables are always the ones the last ``make bench`` measured.

Usage: python -m tools.paste_bench [--doc docs/benchmarks.md] [--dir build/bench]
"""

import argparse
import pathlib
import re

from tools.package_alias import ROOT


def paste(document, tables):
    """``document`` with every marked block replaced by its table; returns (text, names)."""
    done = []

    def replace(match):
        name = match.group(1)
        if name not in tables:
            return match.group(0)
        done.append(name)
        return f"<!-- bench:{name} -->\n```\n{tables[name].rstrip()}\n```\n<!-- /bench:{name} -->"

    text = re.sub(r"<!-- bench:([\w-]+) -->.*?<!-- /bench:\1 -->", replace, document, flags=re.S)
    return text, done


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--doc", default=str(ROOT / "docs" / "benchmarks.md"))
    parser.add_argument("--dir", default=str(ROOT / "build" / "bench"))
    args = parser.parse_args(argv)
    tables = {p.stem: p.read_text() for p in sorted(pathlib.Path(args.dir).glob("*.txt"))}
    doc = pathlib.Path(args.doc)
    text, done = paste(doc.read_text(), tables)
    doc.write_text(text)
    missing = sorted(set(tables) - set(done))
    print(f"{doc.name}: pasted {', '.join(done) or 'nothing'}"
          + (f"; no marker for {', '.join(missing)}" if missing else ""))


if __name__ == "__main__":
    main()
