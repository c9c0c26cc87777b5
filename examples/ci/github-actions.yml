# .github/workflows/validate.yml: build the wheel once, install it in a
# fresh job, run the validation suite and publish its JUnit XML.
name: ecompass validation
on: [push, pull_request]

jobs:
  wheel:
    runs-on: ubuntu-latest
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.12"
      - run: python -m pip install build
      - run: python -m build --wheel --outdir dist
      - uses: actions/upload-artifact@v4
        with:
          name: wheel
          path: dist/*.whl

  validate:
    needs: wheel
    runs-on: ubuntu-latest
    permissions:
      checks: write            # the reporter adds a check run with the results
    steps:
      - uses: actions/setup-python@v5
        with:
          python-version: "3.12"
      - uses: actions/download-artifact@v4
        with:
          name: wheel
          path: dist
      - run: python -m pip install dist/*.whl      # or: pip install ecompass
      # exit 1 when a scenario fails, so the job fails; the file is written first
      - run: ecompass validate --junit results.xml
      - uses: mikepenz/action-junit-report@v5
        if: always()            # report the failures too
        with:
          report_paths: results.xml
