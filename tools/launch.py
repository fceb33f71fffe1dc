"""Entry point of the ``./eigenmotion`` launcher: alias the package, run its CLI."""

import sys

from tools.package_alias import load_package


def run():
    load_package()
    from eigenmotion.cli import main

    return main(sys.argv[1:])


if __name__ == "__main__":
    sys.exit(run())
