"""The ``telesar`` command line's modules, one per command (``telesar.cli`` puts them together):
the front end, above every layer it drives (docs/architecture.md). ``args``: the typed
arguments and the one rule for outputs; ``robot``: which arm a command runs on."""
