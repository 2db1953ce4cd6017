"""The `pnsa` console script: catches Ctrl-C even while the CLI's libraries are still importing."""

import sys


def main() -> None:
    try:
        from pnsa_cli.cli import main as cli_main
    except KeyboardInterrupt:
        sys.stderr.write("interrupted\n")
        sys.exit(130)
    cli_main()
