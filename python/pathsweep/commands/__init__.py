"""Subcommands that live in their own modules; see `pathsweep.cli.COMMAND_MODULES`."""
