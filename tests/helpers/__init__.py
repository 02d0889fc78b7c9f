"""Helpers shared by the tests: in-memory fixture builders (``builders``) and references
that do not use fixstiff's formulas (``exact_overlap``, ``exact_tips``).

Importable as ``helpers.<module>`` because pytest puts ``tests/`` on ``sys.path``
(``pythonpath`` in pyproject.toml); ``tests/conftest.py`` has pytest rewrite their asserts.
"""
