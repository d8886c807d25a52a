"""`python -m ssmcheck` runs the command line."""

from .cli import main

main()
