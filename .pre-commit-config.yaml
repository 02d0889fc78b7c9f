# pre-commit hooks for working on fixstiff itself (`pre-commit install`); the hook that
# other repositories use is in .pre-commit-hooks.yaml.
#
# The hooks run the tools of the dev extra from the active environment
# (`pip install -e '.[dev]'`), so that pre-commit, .ci/run and a manual run use the same
# versions and the same configuration (pyproject.toml).
repos:
  - repo: local
    hooks:
      - id: ruff
        name: ruff check
        entry: ruff check --force-exclude
        language: system
        types_or: [python, pyi]
        require_serial: true
      - id: ruff-format
        name: ruff format
        entry: ruff format --force-exclude
        language: system
        types_or: [python, pyi]
        require_serial: true
      - id: mypy
        name: mypy (fixstiff/)
        # the whole package, as configured in pyproject.toml: a change in one module can
        # break the types of another
        entry: mypy
        language: system
        files: ^(fixstiff/|pyproject\.toml$)
        pass_filenames: false
        require_serial: true
