#!/usr/bin/env bash
# What `make test` needs beyond cargo, installed when missing: pdftotext
# (poppler-utils) reads the report's text, chromium renders its HTML twin,
# the official Python MCAP reader checks that our logs decode,
# Biopython reads the annotated tree back, and scipy writes the MATLAB .mat
# fixtures of the importer's tests (tools/fixtures/write_mat_fixtures.py). A prerequisite that cannot be
# installed fails here, loudly, rather than skipping a test later.
set -euo pipefail

need_root() {
  if [ "$(id -u)" -ne 0 ]; then
    if command -v sudo >/dev/null; then sudo "$@"; else
      echo "prerequisites: '$*' needs root (or sudo)" >&2; exit 1; fi
  else "$@"; fi
}

if ! command -v pdftotext >/dev/null; then
  echo "prerequisites: installing poppler-utils (pdftotext)"
  need_root apt-get update -qq
  need_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq poppler-utils >/dev/null
fi

if ! command -v chromium >/dev/null; then
  echo "prerequisites: installing chromium (the HTML report is tested in a headless browser)"
  need_root apt-get update -qq
  need_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null
fi

if ! command -v python3 >/dev/null; then
  echo "prerequisites: python3 is missing; install it (the MCAP reader check needs it)" >&2
  exit 1
fi
if ! python3 -c "import mcap, mcap_protobuf.decoder" 2>/dev/null; then
  echo "prerequisites: installing the Python MCAP reader (mcap, mcap-protobuf-support)"
  python3 -m pip install --quiet --disable-pip-version-check mcap mcap-protobuf-support
fi
if ! python3 -c "import Bio.Phylo" 2>/dev/null; then
  echo "prerequisites: installing Biopython (reads the annotated NEXUS tree back)"
  python3 -m pip install --quiet --disable-pip-version-check biopython
fi
if ! python3 -c "import scipy.io, numpy" 2>/dev/null; then
  echo "prerequisites: installing scipy (writes the .mat fixtures the importer's tests read)"
  python3 -m pip install --quiet --disable-pip-version-check scipy
fi
