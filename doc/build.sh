#!/usr/bin/env bash
# Build the HTML documentation into doc/_build/html, treating warnings as errors.
#   bash doc/build.sh          run every gallery example (timed in the README)
#   bash doc/build.sh --fast   render the gallery without running the examples
# The examples that share a fitted model (the paper's and the default one, on
# all letters) find it in SHIFTNMF_GALLERY_CACHE, saved there by the first; the
# build makes a fresh one and removes it afterwards, so no fit is ever reused
# from an older version of the code.
# Needs the doc extra (pip install -e '.[doc]'); the gallery reads the data from
# SHIFTNMF_DATA, and BasicMotions from SHIFTNMF_BASIC_MOTIONS (see doc/install.rst). PYTHON picks the interpreter (default:
# python); any further arguments go to sphinx-build.
set -euo pipefail
cd "$(dirname "$0")/.."

if [[ -z "${SHIFTNMF_GALLERY_CACHE:-}" ]]; then
    SHIFTNMF_GALLERY_CACHE="$(mktemp -d)"
    trap 'rm -rf "$SHIFTNMF_GALLERY_CACHE"' EXIT
fi
export SHIFTNMF_GALLERY_CACHE

options=()
if [[ "${1:-}" == "--fast" ]]; then
    options+=(-D plot_gallery=0)
    shift
fi
"${PYTHON:-python}" -m sphinx -W --keep-going -b html "${options[@]}" "$@" doc doc/_build/html
