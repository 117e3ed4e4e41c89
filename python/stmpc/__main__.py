"""``python -m stmpc``: the same command line as ``stmpc`` (:func:`stmpc.cli.main`)."""

from stmpc.cli import main

raise SystemExit(main())
