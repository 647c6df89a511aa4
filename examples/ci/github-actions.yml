# Step-response specs on a fresh runner, with the kernel cache kept
# between runs: the first run compiles each diagram once, later runs load
# it (the key changes with smtrack_blocks', Python's, numba's and numpy's
# versions and the CPU, so a stale cache is never used).
name: step-response specs
on: [push, pull_request]
jobs:
  specs:
    runs-on: ubuntu-latest
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"
      - run: pip install "smtrack_blocks[fast]" pytest
      - id: kernels
        run: echo "key=$(smtrack cache --key)" >> "$GITHUB_OUTPUT"
      - uses: actions/cache@v4
        with:
          path: ~/.cache/smtrack-kernels
          key: ${{ steps.kernels.outputs.key }}
      - run: pytest --smtrack-cache-dir ~/.cache/smtrack-kernels examples/ci
