"""Thin DVC stage entry points, run as ``python -m stages.NAME`` from the repository root.

(Run as modules, not as ``python stages/NAME.py``: the script folder would then come first on
``sys.path`` and ``stages/select.py`` would shadow the standard library's ``select``.)
"""
