#!/usr/bin/env bash
# Build the HTML documentation into doc/_build/html, treating warnings as errors.
#   bash doc/build.sh          run every gallery example (timed in the README)
#   bash doc/build.sh --fast   render the gallery without running the examples
# Needs the doc extra (pip install -e '.[doc]'); the gallery reads the data from
# SHIFTNMF_DATA (see doc/install.rst). PYTHON picks the interpreter (default:
# python); any further arguments go to sphinx-build.
set -euo pipefail
cd "$(dirname "$0")/.."

options=()
if [[ "${1:-}" == "--fast" ]]; then
    options+=(-D plot_gallery=0)
    shift
fi
"${PYTHON:-python}" -m sphinx -W --keep-going -b html "${options[@]}" "$@" doc doc/_build/html
