# pre-commit hook definitions for other repositories (https://pre-commit.com):
#
#   repos:
#     - repo: https://github.com/<owner>/fixstiff
#       rev: v0.1.0
#       hooks:
#         - id: fixstiff-check
#
# The hook runs `fixstiff check` on the staged fixture files: files named *.fixture.yaml or
# *.fixture.yml (override `files:` in your .pre-commit-config.yaml for other names, and add
# rule flags with `args:`, e.g. args: [--stability, stable]).
- id: fixstiff-check
  name: fixstiff check (fixture design rules)
  description: Check fixture files against their requirements (stability, deflection, contact pressure, Hertz validity).
  entry: fixstiff check
  language: python
  files: '\.fixture\.ya?ml$'
  types: [file]
  pass_filenames: true
  require_serial: false
