# The push gate on GitHub Actions: copy this file to .github/workflows/push-gate.yml.
# It installs the project, runs the gate (exit 1 when a check falls short), shows every check as a test, and
# keeps the JUnit report, the figures and the plot as artifacts, pass or fail.
name: push gate

on:
  push:
    branches: [main]
  pull_request:
  workflow_dispatch:

permissions:
  contents: read
  checks: write  # the test report below

jobs:
  push-gate:
    runs-on: ubuntu-latest
    timeout-minutes: 30
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"
          cache: pip
      - name: Install
        run: |
          python -m pip install --upgrade pip
          pip install -e .
      - name: Run the push gate
        run: >-
          python run_sim.py gate --config gates/default.toml
          --junit reports/push-gate.xml --json reports/push-gate.json --plot reports/push-gate.png
      - name: Show the checks as tests
        if: always()
        continue-on-error: true  # a fork's pull request gets a read-only token: the gate step decides
        uses: mikepenz/action-junit-report@v4
        with:
          report_paths: reports/push-gate.xml
          include_passed: true
          detailed_summary: true
      - name: Keep the report and the plot
        if: always()
        uses: actions/upload-artifact@v4
        with:
          name: push-gate
          path: reports/
