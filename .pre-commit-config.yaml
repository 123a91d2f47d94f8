# pre-commit hooks: `pip install pre-commit && pre-commit install` (needs network for the hook repos;
# CI does not run these: scripts/test.sh runs the same ruff and mypy gates from the dev extras).
# The ruff hook runs the dev extras' ruff pin (tests/test_gates.py keeps them equal); mypy is the venv's.
repos:
  - repo: https://github.com/astral-sh/ruff-pre-commit
    rev: v0.17.5
    hooks:
      - id: ruff
        args: [--fix]
        types_or: [python, pyi, jupyter]
      - id: ruff-format
        types_or: [python, pyi, jupyter]
  - repo: https://github.com/kynan/nbstripout
    rev: 0.9.1
    hooks:
      - id: nbstripout  # notebooks are committed without outputs or execution counts
  - repo: local  # mypy checks imports against the project's dependencies: the venv's mypy, not an isolated one
    hooks:
      - id: mypy
        name: mypy
        entry: scripts/typecheck.sh  # the venv's mypy (scripts/test.sh installs it), as in scripts/test.sh
        language: system
        pass_filenames: false
        types: [python]
