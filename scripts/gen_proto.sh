#!/usr/bin/env bash
# Regenerate the Python code of the project messages (recorder/proto/kejia/*.proto).
#
#   bash scripts/gen_proto.sh
#
# Uses grpcio-tools' bundled protoc (a dev dependency), so no system protoc is needed.
# File names are relative to the repository root, so that cross-file imports become
# ``from recorder.proto.kejia import common_pb2`` in the generated code.
set -euo pipefail
cd "$(dirname "$0")/.."
PY="${PYTHON:-.venv/bin/python}"
"$PY" -m grpc_tools.protoc -I . \
    --python_out=. --pyi_out=. \
    recorder/proto/kejia/*.proto
echo "generated: $(ls recorder/proto/kejia/*_pb2.py | tr '\n' ' ')"
