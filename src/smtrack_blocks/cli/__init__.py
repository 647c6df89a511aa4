"""The ``smtrack`` command: :func:`~.main.main` and the commands of the
FMU, sweep and study packages (registered only when their extras are
installed)."""
