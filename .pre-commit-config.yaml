# pre-commit hooks for contributors: `pip install pre-commit && pre-commit install`.
# ruff is pinned to the range of setup.py TEST_REQUIRES and reads ruff.toml, so the hook, CI's
# lint test (test/test_lint.py) and `.venv/bin/ruff check .` give the same verdict.
repos:
  - repo: local
    hooks:
      - id: ruff
        name: ruff check
        entry: ruff check --force-exclude
        language: python
        additional_dependencies: ['ruff>=0.17,<0.18']
        types_or: [python, pyi]
        require_serial: true
