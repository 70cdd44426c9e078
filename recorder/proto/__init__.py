"""Protobuf definitions of the project messages and their generated code.

The ``.proto`` files live in ``recorder/proto/kejia/`` (protobuf package ``kejia``);
regenerate the ``*_pb2.py``/``*_pb2.pyi`` files with ``bash scripts/gen_proto.sh``.
"""
