"""One module per sub-command of ``kejia``.

Each module defines ``NAME``, ``HELP`` and two functions:

- ``add_arguments(parser: argparse.ArgumentParser) -> None`` declares its options;
- ``run(args: argparse.Namespace) -> int`` does the work and returns the exit code.

Modules import heavy dependencies (open3d, clingo, rerun) inside ``run`` so that
``kejia --help`` stays fast. They are listed in :data:`kejia.cli.COMMANDS`.
"""
