# `pip install pre-commit && pre-commit install`: lint and format on every commit (CI runs the same checks).
repos:
  - repo: https://github.com/astral-sh/ruff-pre-commit
    rev: v0.17.7
    hooks:
      - id: ruff
        args: [--fix]
      - id: ruff-format
  - repo: https://github.com/pre-commit/pre-commit-hooks
    rev: v5.0.0
    hooks:
      - id: check-added-large-files
        args: [--maxkb=1024]
        exclude: ^leggedrl/policies/
      - id: end-of-file-fixer
      - id: trailing-whitespace
