"""Parameters: the spec of every tunable number and the typed configurations built from it
(:mod:`.spec`), the interface contract (:mod:`.interface`), the package's parameter files
(:mod:`.files`) and every node's table (:mod:`.tables`).
"""
