"""`piezo`, the package's command line: :mod:`.main` is its entry point and lists the verbs,
each the module of its name here (`piezo bench`'s benchmarks: :mod:`.bench`); :mod:`.verb` is
what every verb shares. Importing the package imports nothing else: `piezo --help` needs only
the standard library."""

__all__ = ["main", "verb"]
