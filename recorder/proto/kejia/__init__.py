"""Generated code of the ``kejia`` protobuf package (do not edit the ``*_pb2`` files)."""
