"""The `hand` command line. One module per command; each defines ``add(subparsers)``."""
